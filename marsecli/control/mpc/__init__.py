"""The tube MPC of (3.76)–(3.82), solved per joint (:mod:`marsecli.control.mpc.solver`).

Its face: :class:`TubeMpc`, built from an :class:`MpcProblem`, whose :meth:`TubeMpc.solve`
returns an :class:`MpcSolution` and whose :meth:`TubeMpc.condensed` states one solve as a
:class:`CondensedQp` for a general solver. The modules behind it, in the order a solve runs:

* :mod:`~marsecli.control.mpc.solver` — :class:`TubeMpc`, the problem set up once;
* :mod:`~marsecli.control.mpc.set_store` — the pivoting's factored active sets;
* :mod:`~marsecli.control.mpc.route` — the solve as one compiled call, ordering the stages;
* :mod:`~marsecli.control.mpc.feasibility` — the least terminal level (is Ω_α in reach?);
* :mod:`~marsecli.control.mpc.pivoting` — block pivoting on the input bounds;
* the state-bounded problem by the dual active-set method:
  :mod:`~marsecli.control.mpc.start` (where each joint starts),
  :mod:`~marsecli.control.mpc.constraints` (the rows and the set's factors),
  :mod:`~marsecli.control.mpc.active_set` (Goldfarb–Idnani at a fixed μ),
  :mod:`~marsecli.control.mpc.certificates` (KKT, pinned joints, the level's lower bound),
  :mod:`~marsecli.control.mpc.state_bounded` (μ by the secular equation);
* :mod:`~marsecli.control.mpc.ism_step` — the MPC + ISM step's torque;
* :mod:`~marsecli.control.mpc.packing` and :mod:`~marsecli.control.mpc.tolerances` — what the
  stages share.
"""

from marsecli.control.mpc.problem import CondensedQp, MpcProblem, MpcSolution
from marsecli.control.mpc.solver import TubeMpc

__all__ = ["CondensedQp", "MpcProblem", "MpcSolution", "TubeMpc"]
