"""Motion data: skeletons, BVH files, vectorised forward kinematics and the body
map from joints to the paper's 16 body parts and limb groups."""
