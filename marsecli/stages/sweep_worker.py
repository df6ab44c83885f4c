"""What a sweep's worker keeps between its tasks (:mod:`marsecli.stages.sweep`): each tuned MPC
built once and each disturbance model loaded once, however many tasks use them; and, at the
end of a sweep, each controller's worst wearer run again as the ``marse simulate`` trial its
replay command writes."""

import copy
from pathlib import Path

from marsecli.control.mpc import MpcProblem, TubeMpc
from marsecli.disturbance.model import DisturbanceGP
from marsecli.io.manifest import file_identity
from marsecli.robot.arm import Arm
from marsecli.stages.disturbance import load_disturbance
from marsecli.stages.mpc import tuned_problem
from marsecli.stages.trial_request import TrialRequest
from marsecli.stages.trials import simulate, simulated_metrics

__all__ = ["WorkerState", "replay_worst"]


class WorkerState:
    """One worker's MPCs, each built once (counted in :attr:`mpc_builds`), and its disturbance
    models, each loaded once (counted in :attr:`disturbance_loads`): a task is given a copy of
    the MPC as it was built, so that it runs exactly as the trial of ``marse simulate`` that
    builds its own (the MPC's caches of factored sets and warm starts start empty); a model is
    never changed by a trial (each trial's predictions keep their own state), so tasks share
    it."""

    def __init__(self) -> None:
        self.mpc_builds = 0
        self.disturbance_loads = 0
        self._built: dict[tuple, tuple[Arm, MpcProblem, TubeMpc]] = {}
        self._models: dict[tuple, tuple[Arm, DisturbanceGP, list[str]]] = {}

    def __getstate__(self) -> dict:
        """Sent to a worker empty: each worker builds and loads its own."""
        return {"mpc_builds": 0, "disturbance_loads": 0, "_built": {}, "_models": {}}

    def mpc(self, arm: Arm, request: TrialRequest, limits: str) -> tuple[MpcProblem, TubeMpc]:
        """The problem of ``request``'s tuned MPC (its file, tube, and the state box of
        ``limits``) and a fresh copy of the MPC built from it."""
        files = (request.mpc_file, request.tube)
        learned = request.entry.learned
        key = (id(arm), *map(file_identity, files), limits, learned)
        if key not in self._built:  # the arm is kept with it, so its id is not reused
            problem = tuned_problem(arm, request.mpc_file, limits, request.tube)
            self._built[key] = (arm, problem, TubeMpc(problem, learned=learned))
            self.mpc_builds += 1
        _, problem, built = self._built[key]
        return problem, copy.deepcopy(built, {id(problem): problem})

    def disturbance(self, path: Path, arm: Arm, dt: float) -> tuple[DisturbanceGP, list[str]]:
        """The disturbance model of the file ``path`` for ``arm`` at the control period ``dt``
        (:func:`~marsecli.stages.disturbance.load_disturbance`) and the trials it learned
        from."""
        key = (id(arm), file_identity(path), dt)
        if key not in self._models:  # the arm is kept with it, so its id is not reused
            self._models[key] = (arm, *load_disturbance(path, arm, dt))
            self.disturbance_loads += 1
        _, model, learned_from = self._models[key]
        return model, list(learned_from)

    def metrics(self, arm: Arm, request: TrialRequest) -> dict:
        """The metrics of ``request``'s trial (:func:`~marsecli.stages.trials.simulated_metrics`)
        with this worker's MPCs and disturbance models."""
        return simulated_metrics(arm, request, self.mpc, self.disturbance)


def replay_worst(arm: Arm, summary: dict, paths: dict, request) -> None:
    """Write the trial of each controller's worst wearer in ``summary`` (``request`` maps a
    grid task to its :class:`TrialRequest`) to ``paths[controller]``, as its replay command
    would, and record there whether the replay's mean RMS equals the sweep's row."""
    for controller, entry in summary["controllers"].items():
        worst = entry.get("worst")
        if worst is None:
            continue
        result = simulate(arm, paths[controller], request(worst))
        worst["trial"] = str(paths[controller])
        worst["replayed_rms_rad"] = result.mean_rms_rad
