"""The records of io/ (tuned MPC, tube, disturbance model, EMG set, swivel set): each writes its
datasets with the units its fields carry and reads back what it wrote (issue 34, Build 2)."""

import dataclasses

import numpy as np
import pytest

from marsecli.errors import SchemaError
from marsecli.io import series
from marsecli.io.contracts import load_artifact
from marsecli.io.disturbance_record import DisturbanceRecord
from marsecli.io.emg_set import EmgSet
from marsecli.io.mpc_record import Tube, TunedMpc
from marsecli.io.records import dataset_units
from marsecli.io.swivel_set import SwivelSet
from marsecli.robot.arm import N_JOINTS


def _tuned() -> TunedMpc:
    rng = np.random.default_rng(0)
    return TunedMpc(
        K=rng.normal(size=(7, 14)),
        Q=np.eye(14),
        R=np.eye(7),
        P=2 * np.eye(14),
        nu_max=np.full(7, 30.0),
        input_reserve=np.ones(7),
        horizon=10,
        dt=0.01,
        feasible_e=np.linspace(-1, 1, 3),
        feasible_de=np.linspace(-2, 2, 4),
        feasible_ok=np.ones((4, 3), np.int8),
        alpha=0.5,
        eta=1.5,
        terminal_set="lmi",
        checks={"holds": True},
        feasible_joint=2,
        feasible_limits="exercise",
        config="[mpc]\n",
    )


def _tube() -> Tube:
    box = np.tile([-1.0, 1.0], (7, 1))
    return Tube(
        vertices=np.zeros((7, 4, 2)),
        equations=np.full((7, 4, 3), np.nan),
        ellipse_a=np.tile(np.eye(2), (7, 1, 1)),
        ellipse_b=np.zeros((7, 2)),
        mismatch=np.zeros((5, 7, 2)),
        z_lo=box,
        z_hi=-box,
        v_lo=-np.ones(7),
        v_hi=np.ones(7),
        limits="workspace",
    )


def _disturbance() -> DisturbanceRecord:
    return DisturbanceRecord(
        **{name: np.ones((14, 3)) for name in ("points", "theta", "beta", "chol_mm", "chol_a")},
        x_mean=np.zeros(21),
        x_scale=np.ones(21),
        y_scale=np.ones(14),
        mismatch=np.zeros((6, 7, 2)),
        r2_greedy=np.ones(14),
        r2_random=np.ones(14),
        lml=np.ones(14),
        arm="marse:abc",
        dt=0.001,
        m=3,
        trials=("t1.h5",),
        controllers=("mpc-ism",),
        filter={"derivative_window": 5},
    )


def _emg() -> EmgSet:
    n = 6
    return EmgSet(
        t=np.arange(n, dtype=float),
        mav=np.ones((n, 8)),
        wl=np.ones((n, 8)),
        label=np.array([0, 1, 2, -1, 0, 1], float),
        **{pair: np.ones((n, 16)) for pair in ("wl_wl", "mav_mav", "wl_mav")},
        start=np.arange(n, dtype=float),
        recording=np.zeros(n),
        train=np.array([0, 1]),
        val=np.array([2]),
        test=np.array([4, 5]),
        streams={"recordings/0/forearm/emg": np.ones((9, 8), np.int8)},
        window=40,
        step=10,
        source="myo",
        classes=("rest", "pronation", "supination"),
        recordings=({"session": "s"},),
    )


def _swivel() -> SwivelSet:
    n = 5
    three = np.ones((n, 3))
    return SwivelSet(
        t=np.arange(n, dtype=float),
        shoulder=three,
        elbow=three,
        wrist=three,
        hand=three,
        psi=np.zeros(n),
        flexion=np.zeros(n),
        target=three,
        o=three,
        q=np.zeros((n, 7)),
        line=np.arange(n, dtype=float),
        h=np.ones((n, 6)),
        source=np.zeros(n),
        train=np.array([0, 1]),
        val=np.array([2]),
        test=np.array([3, 4]),
        counts={"kept": n},
        arm="right",
        limits="exercise",
        recordings=({"file": "k.csv"},),
    )


def _same(a, b) -> None:
    for f in dataclasses.fields(a):
        x, y = getattr(a, f.name), getattr(b, f.name)
        if isinstance(x, np.ndarray) or isinstance(y, np.ndarray):
            np.testing.assert_array_equal(x, y)
        elif isinstance(x, dict) and any(isinstance(v, np.ndarray) for v in x.values()):
            assert x.keys() == y.keys()
            for key in x:
                np.testing.assert_array_equal(x[key], y[key])
        elif f.name != "inputs":  # a sequence reads back as JSON's list; NaN defaults are equal
            assert _listed(x) == _listed(y) or (x != x and y != y), f.name


def _listed(value):
    return list(value) if isinstance(value, tuple) else value


@pytest.mark.parametrize("make", [_tuned, _tube, _disturbance, _emg, _swivel])
def test_a_record_reads_back_what_it_wrote_with_its_fields_units(tmp_path, make):
    record = make()
    path = tmp_path / "r.h5"
    record.write(path)
    _same(record, type(record).read(path))
    written = load_artifact(path)
    for name, unit in dataset_units(type(record)).items():
        if name in written.data:
            assert written.units[name] == unit, name


def test_a_tuned_mpc_no_tuning_gives_is_refused_in_one_line(tmp_path):
    path = tmp_path / "mpc.h5"
    dataclasses.replace(_tuned(), R=-np.eye(7)).write(path)
    with pytest.raises(SchemaError, match=r"mpc\.h5: its terminal level alpha, weights R > 0"):
        TunedMpc.read(path)


def test_a_tuned_mpc_whose_feasible_grid_is_not_its_axes_is_refused_in_one_line(tmp_path):
    """The report checked the grid's shape (its columns only) when it drew it; the read checks
    it whole."""
    path = tmp_path / "mpc.h5"
    dataclasses.replace(_tuned(), feasible_ok=np.ones((3, 3), np.int8)).write(path)
    with pytest.raises(SchemaError, match=r"mpc\.h5: 'feasible/ok' has shape \(3, 3\), not the"):
        TunedMpc.read(path)


def test_the_records_joints_are_the_arms():
    assert series.N_JOINTS == N_JOINTS
