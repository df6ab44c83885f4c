"""CSV tables: round trips and every refusal names the file and the line."""

import numpy as np
import pytest

from marsecli.errors import InputError
from marsecli.io.tables import read_joints, read_table, write_joints
from marsecli.targets import read_targets, write_targets
from marsecli.trajectories import infinity_exercise

HEADER = "t,wx,wy,wz,alpha,beta,gamma"


def test_targets_round_trip_exactly(tmp_path):
    traj = infinity_exercise(np.linspace(0, 16, 101))
    path = tmp_path / "targets.csv"
    write_targets(path, traj)
    back = read_targets(path)
    np.testing.assert_array_equal(back.wrist, traj.wrist)
    np.testing.assert_array_equal(back.euler, traj.euler)
    np.testing.assert_array_equal(back.psi, traj.psi)


@pytest.mark.parametrize("suffix", [".csv", ".h5"])
def test_joints_round_trip(tmp_path, suffix):
    t = np.linspace(0, 1, 11)
    q = np.random.default_rng(0).normal(size=(11, 7))
    path = tmp_path / f"joints{suffix}"
    write_joints(path, t, q)
    t2, q2 = read_joints(path)
    np.testing.assert_array_equal(t2, t)
    np.testing.assert_array_equal(q2, q)


def test_windows_line_ends_bom_and_extra_columns(tmp_path):
    path = tmp_path / "win.csv"
    path.write_bytes(("\ufeff" + HEADER + ",psi,note\r\n0,0.3,0.1,0.3,3.1,0,0,-0.2,7\r\n").encode())
    targets = read_targets(path)
    assert targets.psi.tolist() == [-0.2]
    other = read_targets(path, swivel_column="note")
    assert other.psi.tolist() == [7.0]


@pytest.mark.parametrize(
    ("body", "message"),
    [
        ("", "empty file"),
        ("t,wx,wy\n0,1,2\n", "missing column"),
        (HEADER + "\n", "no data rows"),
        (HEADER + "\n0,0.3,0.1,0.3,3.1,0\n", "bad.csv:2: 6 fields"),
        (HEADER + "\n0,0.3,0.1,0.3,3.1,0,x\n", "bad.csv:2: column gamma: .x. is not a number"),
        (
            HEADER + "\n0,0.3,0.1,0.3,3.1,0,0\n1,0.3,nan,0.3,3.1,0,0\n",
            "bad.csv:3: column wy: nan is not a finite number",
        ),
        (
            HEADER + "\n0,0.3,0.1,0.3,3.1,0,0\n0,0.3,0.1,0.3,3.1,0,0\n",
            "bad.csv:3: time does not increase",
        ),
        ("t,t,wx\n0,0,0\n", "repeated column"),
    ],
)
def test_bad_tables_are_refused_with_their_line(tmp_path, body, message):
    path = tmp_path / "bad.csv"
    path.write_text(body)
    with pytest.raises(InputError, match=message):
        read_targets(path)


def test_binary_and_missing_files(tmp_path):
    path = tmp_path / "bin.csv"
    path.write_bytes(b"\xff\xfe\x00\x81garbage")
    with pytest.raises(InputError, match="not a text file"):
        read_table(path, ["t"])
    with pytest.raises(InputError, match="no such file"):
        read_table(tmp_path / "absent.csv", ["t"])
    with pytest.raises(InputError, match="is a folder"):
        read_table(tmp_path, ["t"])
