"""Inverse kinematics: chains, targets, the Jacobian, the solvers, solves over frames."""
