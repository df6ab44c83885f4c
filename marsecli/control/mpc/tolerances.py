"""The tolerances every stage of the MPC solve shares."""

__all__ = ["KKT_TOL", "MU_MAX"]

#: Tolerance of the KKT certificate (relative) and the largest multiplier tried.
KKT_TOL = 1e-10
MU_MAX = 1e12
