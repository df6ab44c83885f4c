"""The arm a command works for (:func:`load_arm`), and the names every package takes from here.

An arm is data (:mod:`marsecli.robot.description`: :class:`Arm`, :class:`JointLimits`,
:data:`N_JOINTS`), written and read in a TOML layout (:mod:`marsecli.robot.arm_toml`), and by
default the ETS-MARSE (:mod:`marsecli.robot.ets_marse`, docs/robot.md).
"""

from pathlib import Path

from marsecli.io.outputs import use_arm
from marsecli.robot.arm_toml import arm_from_toml, arm_to_toml, toml_fingerprint
from marsecli.robot.description import N_JOINTS, Arm, JointLimits
from marsecli.robot.ets_marse import ets_marse

__all__ = ["N_JOINTS", "Arm", "JointLimits", "arm_to_toml", "ets_marse", "load_arm"]


def load_arm(path: Path | None) -> Arm:
    """The arm described in the TOML file ``path`` (``marse model show --toml`` writes one), or
    the ETS-MARSE when ``path`` is ``None``. Within a ``marse`` command, the command then works
    for it: the artifacts it writes carry its fingerprint, and those made for another arm are
    refused."""
    arm = ets_marse() if path is None else arm_from_toml(path)
    use_arm(arm.name, toml_fingerprint(arm))
    return arm
