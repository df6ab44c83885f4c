"""marse: learning-based upper-limb robotic rehabilitation for 7-DoF exoskeletons.

The ``marse`` command line (``marsecli.cli``) is a thin layer over the library; from Python,
the names of :data:`__all__` are the documented way in (docs/api/): the arm, a simulated trial
and its evaluation, the controller catalogue, the recording readers, the artifact records (each
the one way to its file) and the typed result every stage returns. A name is imported on first
use, so ``import marsecli`` (and the command's start) stays fast.

>>> from pathlib import Path
>>> import marsecli
>>> arm = marsecli.load_arm(None)  # the ETS-MARSE
>>> "fxt-sta-ppc" in marsecli.controllers()
True
>>> request = marsecli.TrialRequest("smc", "elbow-flexion", duration=0.5)
>>> marsecli.simulate(arm, Path("trial.h5"), request).steps
501
>>> row = marsecli.evaluate(arm, [Path("trial.h5")]).trials["trial.h5"]
>>> row["controller"], row["mean_rms_rad"] < 0.01
('smc', True)
>>> marsecli.TrialRecord.read(Path("trial.h5")).q.shape
(501, 7)
"""

from importlib import import_module

from marsecli.startup import quiet_start

quiet_start()  # first: a Ctrl-C while the command loads is one line, not a traceback

from marsecli import compiled_cache  # noqa: E402
from marsecli.io.package import installed_version  # noqa: E402

compiled_cache.configure()  # before anything imports Numba

#: "0.0.0+unknown" when running from a source tree that was not installed.
__version__ = installed_version("marse") or "0.0.0+unknown"

#: Each public name and the module it is defined in (with the name it has there, where the
#: package's name says more), imported when the name is first used.
_PUBLIC = {
    "Arm": "marsecli.robot.description",
    "load_arm": "marsecli.robot.arm",
    "controller": ("marsecli.control.catalogue", "entry"),
    "controllers": ("marsecli.control.catalogue", "names"),
    "register_controller": ("marsecli.control.catalogue", "register"),
    "ControllerEntry": "marsecli.control.catalogue",
    "ControllerBuild": "marsecli.control.catalogue",
    "ControllerRoles": "marsecli.control.catalogue",
    "TrialRequest": "marsecli.stages.trial_request",
    "simulate": "marsecli.stages.trials",
    "evaluate": "marsecli.stages.evaluate",
    "read_kinect": "marsecli.ingest.kinect_read",
    "ReadOptions": "marsecli.ingest.kinect_frames",
    "KinectFrames": "marsecli.ingest.kinect_frames",
    "read_session": "marsecli.ingest.myo",
    "MyoSession": "marsecli.ingest.myo",
    "read_run": "marsecli.io.runs",
    "Run": "marsecli.io.runs",
    "load_artifact": "marsecli.io.contracts",
    "Artifact": "marsecli.io.artifacts",
    "TrialRecord": "marsecli.io.trial",
    "SweepTable": "marsecli.io.sweeptable",
    "TunedMpc": "marsecli.io.mpc_record",
    "Tube": "marsecli.io.mpc_record",
    "DisturbanceRecord": "marsecli.io.disturbance_record",
    "EmgSet": "marsecli.io.emg_set",
    "SwivelSet": "marsecli.io.swivel_set",
    "Result": "marsecli.results",
}

__all__ = ["__version__", *_PUBLIC]


def __getattr__(name: str) -> object:
    """A public name, imported from its module on first use (PEP 562)."""
    if name not in _PUBLIC:
        raise AttributeError(f"module 'marsecli' has no attribute '{name}'")
    module, inner = _PUBLIC[name] if isinstance(_PUBLIC[name], tuple) else (_PUBLIC[name], name)
    value = getattr(import_module(module), inner)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted({*globals(), *_PUBLIC})
