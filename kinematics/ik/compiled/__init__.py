"""The compiled (numba) side of inverse kinematics: the iteration loop and what it calls.

The loop (:mod:`.kernel`) and the bundles it takes (:mod:`.bundles`), the
step rules (:mod:`.rules`) and their dense linear algebra (:mod:`.linalg`),
cyclic coordinate descent (:mod:`.ccd`), strict priorities
(:mod:`.priority`) and restarts (:mod:`.restarts`). The Python side that
checks and prepares a solve is in :mod:`kinematics.ik`.
"""
