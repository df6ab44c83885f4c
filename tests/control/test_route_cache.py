"""The MPC's compiled route costs a process no compilation once Numba's cache holds it: its
data structure is built by cached code, not by the structure's own constructor, which Numba
compiles anew in every process (seconds for each sweep worker and each trial command)."""

import subprocess
import sys
from pathlib import Path

PROBE = """
import sys
import numpy as np
from numba.core import event
from marsecli.control.mpc import MpcProblem, TubeMpc
from marsecli.control.terminal import terminal_ingredients
from marsecli.robot.arm import ets_marse
from tests.conftest import K1, K2, NU, Q, R

compiled = []

class Compiles(event.Listener):
    def on_start(self, ev):
        compiled.append(ev.data["dispatcher"].py_func.__qualname__)

    def on_end(self, ev):
        pass

arm = ets_marse()
t = terminal_ingredients(K1, K2, Q, R, NU, eta=3.6)
box = arm.limits("exercise")
v = np.asarray(arm.velocity_max)
z_lo = np.column_stack([box.lower, -v])
z_hi = np.column_stack([box.upper, v])
problem = MpcProblem.from_ingredients(t.k, t.q, t.r, t.p, t.alpha, t.nu_max, z_lo, z_hi, 10, 1e-3)
z0 = np.zeros((7, 2))
z0[:, 0] = (np.asarray(box.lower) + np.asarray(box.upper)) / 2
with event.install_listener("numba:compile", Compiles()):
    TubeMpc(problem).solve(z0, np.repeat(z0[None], 11, 0))
print(compiled)
"""


def _compiled() -> str:
    root = Path(__file__).parents[2]
    done = subprocess.run(
        [sys.executable, "-c", PROBE], capture_output=True, text=True, check=True, cwd=root
    )
    return done.stdout.strip()


def test_a_second_process_solves_without_compiling():
    _compiled()  # fills the cache where it is empty
    assert _compiled() == "[]"
