// A 1 mm × 1 mm column of cartilage (z from 0.5 to 2 mm) bonded to a layer
// of bone (z from 0 to 0.5 mm): a cheap two-region sample for tests.
// Physical groups: volumes cartilage, bone; surfaces top, bottom, sides.
SetFactory("OpenCASCADE");
W = 1e-3;
L = 2e-3;
Lb = 0.5e-3;
If (!Exists(h))
  h = 0.25e-3;
EndIf
Box(1) = {0, 0, 0, W, W, Lb};
Box(2) = {0, 0, Lb, W, W, L - Lb};
BooleanFragments{ Volume{1}; Delete; }{ Volume{2}; Delete; }
eps = 1e-7;
top[] = Surface In BoundingBox{-eps, -eps, L - eps, W + eps, W + eps, L + eps};
bottom[] = Surface In BoundingBox{-eps, -eps, -eps, W + eps, W + eps, eps};
sides[] = Surface In BoundingBox{-eps, -eps, -eps, eps, W + eps, L + eps};
sides[] += Surface In BoundingBox{W - eps, -eps, -eps, W + eps, W + eps, L + eps};
sides[] += Surface In BoundingBox{-eps, -eps, -eps, W + eps, eps, L + eps};
sides[] += Surface In BoundingBox{-eps, W - eps, -eps, W + eps, W + eps, L + eps};
Physical Volume("bone") = {1};
Physical Volume("cartilage") = {2};
Physical Surface("top") = top[];
Physical Surface("bottom") = bottom[];
Physical Surface("sides") = sides[];
Mesh.CharacteristicLengthMin = h;
Mesh.CharacteristicLengthMax = h;
