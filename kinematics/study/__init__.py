"""The parameter study of the IK solvers and its figure."""
