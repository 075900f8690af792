"""The ``kinematics`` command line: one module per command."""
