"""Property tests (hypothesis): whatever the readings and the controller's command — random,
corrupted, non-finite — the supervisor's torque is finite and within the limits and it never
raises; and every ingest parser, fed arbitrary bytes, either parses or refuses with a
:class:`~marsecli.errors.MarseError`, never another exception."""

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from marsecli.control.protocol import WithoutSolver
from marsecli.errors import MarseError
from marsecli.ingest.kinect_read import read_kinect
from marsecli.ingest.myo import read_labels, read_session
from marsecli.ingest.ninapro import read_ninapro
from marsecli.io.tables import read_joints
from marsecli.robot.arm import ets_marse
from marsecli.robot.model import build_model
from marsecli.safety.supervisor import SafetySettings, Supervisor
from marsecli.sim.references import make_reference
from marsecli.targets import read_targets

ARM = ets_marse()
MODEL = build_model(ARM)
REFERENCE = make_reference(ARM, "elbow-flexion")
value = st.one_of(
    st.floats(-10, 10, allow_nan=False),
    st.sampled_from([np.nan, np.inf, -np.inf, 1e300, -1e300, 0.0]),
)
vector = st.lists(value, min_size=7, max_size=7).map(np.array)


class Scripted(WithoutSolver):
    """A controller whose commands the test draws (any values at all)."""

    def __init__(self, commands):
        self.commands = commands

    def reset(self, steps):
        pass

    def signals(self, steps):
        return {}

    def step(self, k, q, dq):
        return self.commands[k % len(self.commands)]


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    readings=st.lists(st.tuples(vector, vector, st.booleans()), min_size=1, max_size=25),
    commands=st.lists(vector, min_size=1, max_size=5),
)
def test_the_supervisors_torque_is_always_finite_and_within_limits(readings, commands):
    """Readings, packets that come or do not (a drop-out), and commands all drawn at random."""
    packets = [0]
    law = Supervisor(
        Scripted(commands),
        MODEL,
        ARM,
        REFERENCE,
        "exercise",
        SafetySettings(),
        sequence=lambda: packets[0],
    )
    law.reset(len(readings))
    for k, (q, dq, arrived) in enumerate(readings):
        packets[0] += arrived
        tau = law.step(k, q, dq)
        assert np.all(np.isfinite(tau))
        assert np.all(tau >= ARM.torque_min) and np.all(tau <= ARM.torque_max)
        assert law.brakes.dtype == bool and law.mode in (0, 1, 2)


def _myo_folder(root, name, data):
    folder = root / name
    folder.mkdir()
    (folder / "emg-1.csv").write_bytes(data)
    (folder / "orientation-1.csv").write_bytes(data)
    return folder


PARSERS = {
    "kinect": lambda root, data: read_kinect(_file(root, "k.csv", data)),
    "myo": lambda root, data: read_session(_myo_folder(root, "band", data)),
    "labels": lambda root, data: read_labels(_file(root, "labels.csv", data)),
    "ninapro": lambda root, data: read_ninapro(_file(root, "S1_E2_A1.mat", data)),
    "targets": lambda root, data: read_targets(_file(root, "t.csv", data)),
    "joints": lambda root, data: read_joints(_file(root, "q.csv", data)),
}


def _file(root, name, data):
    path = root / name
    path.write_bytes(data)
    return path


csv_like = st.one_of(
    st.binary(max_size=300),
    st.lists(
        st.sampled_from(
            [
                "timestamp,x,y,z,w",
                "timestamp,emg1,emg2,emg3,emg4,emg5,emg6,emg7,emg8",
                "t,wx,wy,wz,alpha,beta,gamma",
                "t,q1,q2,q3,q4,q5,q6,q7",
                "start_us,end_us,movement",
                "1,2,3,4,5",
                "nan,inf,-1e999",
                "# c : d",
                "1e6,0.5,0.5,0.5,0.5",
                "",
                ",,,",
                "1,rest,2",
            ]
        ),
        max_size=8,
    ).map(lambda lines: "\n".join(lines).encode()),
)


@pytest.mark.parametrize("parser", sorted(PARSERS))
@settings(
    max_examples=40, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(data=csv_like)
def test_parsers_refuse_garbage_cleanly(tmp_path_factory, parser, data):
    root = tmp_path_factory.mktemp(parser)
    try:
        PARSERS[parser](root, data)
    except MarseError:
        pass  # refused with a message: what the command line prints as `error: …`
