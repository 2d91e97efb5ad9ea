"""The cloth model: extended position-based dynamics (XPBD) on garment particle meshes.

Pure numpy/numba, no pydrake: a LeafSystem wraps it and feeds it the scene graph's shapes.

* `mesh`, `triangulate`, `outlines`, `polygon`: particle meshes with part labels;
* `fabrics`, `garments`: materials and the garment library (real sizes);
* `constraints`, `model`: stretch/shear/bending constraints and the cloth model;
* `state`: `ClothState` (what changes) and `ClothParams` (solver settings);
* `colliders`, `sdf`: rigid collision shapes; `self_collision`: the spatial hash;
* `kernels`: the compiled substep loop; `solver`: `step`, one station step;
* `grasp`: pinching with a parallel gripper, slip; `ironing`: pressing and heat-setting;
* `folding`, `wrinkles`, `scenes`: scene generators with ground truth; `washer_scenes`: a
  garment inside the washer's drum, over its door rim or on the floor (for the inspections).
"""
