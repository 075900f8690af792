"""The core: skeletons, motions, rotations and forward kinematics."""
