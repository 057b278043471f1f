// The paper's confined-compression sample (MODEL §7): a cylinder of radius
// Rc = 2.5 mm and height L = 2 mm, axis along z, bottom at z = 0.
// Physical groups: volume, top (z = L), bottom (z = 0), lateral.
//
// A disk meshed with triangles of size h, extruded along z in n layers
// whose thickness shrinks geometrically toward the drained top (ratio q
// between neighbouring layers), where the consolidation front starts: the
// same grading the 1D column needs. Extrusion without recombination gives
// tetrahedra (three per prism). Override h, n, q with -setnumber.
SetFactory("OpenCASCADE");
Rc = 2.5e-3;
L = 2e-3;
If (!Exists(h))
  h = 0.8e-3;
EndIf
If (!Exists(n))
  n = 8;
EndIf
If (!Exists(q))
  q = 1.35;
EndIf
// Cumulative layer heights (fractions of L), the thinnest layer on top.
total = 0;
For i In {0:n-1}
  total += q^(-i);
EndFor
acc = 0;
For i In {0:n-1}
  acc += q^(-i) / total;
  one[i] = 1;
  heights[i] = acc;
EndFor
heights[n-1] = 1;
Disk(1) = {0, 0, 0, Rc};
out[] = Extrude {0, 0, L} { Surface{1}; Layers{ one[], heights[] }; };
Physical Volume("volume") = {out[1]};
Physical Surface("top") = {out[0]};
Physical Surface("bottom") = {1};
Physical Surface("lateral") = {out[{2:#out[]-1}]};
Mesh.CharacteristicLengthMin = h;
Mesh.CharacteristicLengthMax = h;
Mesh.ElementOrder = 2;
Mesh.MshFileVersion = 4.1;
