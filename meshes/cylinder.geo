// The paper's confined-compression sample (MODEL §7): a cylinder of radius
// Rc = 2.5 mm and height L = 2 mm, axis along z, bottom at z = 0.
// Physical groups: volume, top (z = L), bottom (z = 0), lateral.
// Element size: h below, or from the command line with -clmin h -clmax h.
SetFactory("OpenCASCADE");
Rc = 2.5e-3;
L = 2e-3;
h = 0.5e-3;
Cylinder(1) = {0, 0, 0, 0, 0, L, Rc};
eps = 1e-7;
top[] = Surface In BoundingBox{-Rc - eps, -Rc - eps, L - eps, Rc + eps, Rc + eps, L + eps};
bottom[] = Surface In BoundingBox{-Rc - eps, -Rc - eps, -eps, Rc + eps, Rc + eps, eps};
lateral[] = Boundary{ Volume{1}; };
lateral[] -= top[];
lateral[] -= bottom[];
Physical Volume("volume") = {1};
Physical Surface("top") = top[];
Physical Surface("bottom") = bottom[];
Physical Surface("lateral") = lateral[];
Mesh.CharacteristicLengthMin = h;
Mesh.CharacteristicLengthMax = h;
Mesh.ElementOrder = 2;
Mesh.MshFileVersion = 4.1;
