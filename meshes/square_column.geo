// A small square column, 1 mm × 1 mm × 2 mm, axis along z: a cheap sample
// for tests. Physical groups: volume, top, bottom, sides.
SetFactory("OpenCASCADE");
W = 1e-3;
L = 2e-3;
If (!Exists(h))
  h = 0.5e-3;
EndIf
Box(1) = {0, 0, 0, W, W, L};
eps = 1e-7;
top[] = Surface In BoundingBox{-eps, -eps, L - eps, W + eps, W + eps, L + eps};
bottom[] = Surface In BoundingBox{-eps, -eps, -eps, W + eps, W + eps, eps};
xmin[] = Surface In BoundingBox{-eps, -eps, -eps, eps, W + eps, L + eps};
xmax[] = Surface In BoundingBox{W - eps, -eps, -eps, W + eps, W + eps, L + eps};
ymin[] = Surface In BoundingBox{-eps, -eps, -eps, W + eps, eps, L + eps};
ymax[] = Surface In BoundingBox{-eps, W - eps, -eps, W + eps, W + eps, L + eps};
Physical Volume("volume") = {1};
Physical Surface("top") = top[];
Physical Surface("bottom") = bottom[];
Physical Surface("sides") = {xmin[], xmax[], ymin[], ymax[]};
Mesh.CharacteristicLengthMin = h;
Mesh.CharacteristicLengthMax = h;
Mesh.ElementOrder = 2;
Mesh.MshFileVersion = 4.1;
