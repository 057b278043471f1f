// The 1 mm × 1 mm × 2 mm column with a physical point and a physical
// curve, to hold a free (unconfined) sample without stiffening it: the
// bottom corner "origin" (0, 0, 0) and the bottom edge "bottom_x_edge"
// (y = 0, z = 0). Physical groups: volume; top, bottom, sides; origin;
// bottom_x_edge.
SetFactory("OpenCASCADE");
W = 1e-3;
L = 2e-3;
If (!Exists(h))
  h = 0.4e-3;
EndIf
Box(1) = {0, 0, 0, W, W, L};
eps = 1e-7;
top[] = Surface In BoundingBox{-eps, -eps, L - eps, W + eps, W + eps, L + eps};
bottom[] = Surface In BoundingBox{-eps, -eps, -eps, W + eps, W + eps, eps};
sides[] = Surface In BoundingBox{-eps, -eps, -eps, eps, W + eps, L + eps};
sides[] += Surface In BoundingBox{W - eps, -eps, -eps, W + eps, W + eps, L + eps};
sides[] += Surface In BoundingBox{-eps, -eps, -eps, W + eps, eps, L + eps};
sides[] += Surface In BoundingBox{-eps, W - eps, -eps, W + eps, W + eps, L + eps};
origin[] = Point In BoundingBox{-eps, -eps, -eps, eps, eps, eps};
edge[] = Curve In BoundingBox{-eps, -eps, -eps, W + eps, eps, eps};
Physical Volume("volume") = {1};
Physical Surface("top") = top[];
Physical Surface("bottom") = bottom[];
Physical Surface("sides") = sides[];
Physical Point("origin") = origin[];
Physical Curve("bottom_x_edge") = edge[];
Mesh.CharacteristicLengthMin = h;
Mesh.CharacteristicLengthMax = h;
