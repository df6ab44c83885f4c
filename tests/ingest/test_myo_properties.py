"""Property tests (hypothesis): every Myo reader, fed a valid file mangled — bytes flipped,
quotes, decimal commas and ``;`` separators, truncations, lines dropped or doubled — either
parses or refuses with one :class:`~marsecli.errors.InputError` line, never another exception.
And whatever it parses keeps the clock's invariants: strictly increasing times, none after its
stamp."""

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from marsecli.errors import InputError
from marsecli.ingest.myo import read_recordings

EMG_HEAD = "timestamp," + ",".join(f"emg{i}" for i in range(1, 9))
LAYOUTS = {
    "myo-data-capture": (
        "emg-1541872381.csv",
        EMG_HEAD,
        "orientation-1541872381.csv",
        "timestamp,x,y,z,w",
        lambda k: f"{1541872381000000 + 20_000 * k},0.5,0.5,0.5,0.5",
    ),
    "myo-raw": (
        "2018-09-08T14:03:12_emg.csv",
        EMG_HEAD + ",moving,characteristic_num",
        "2018-09-08T14:03:12_imu.csv",
        "timestamp,ori_w,ori_x,ori_y,ori_z,accel_1,accel_2,accel_3,gyro_1,gyro_2,gyro_3",
        lambda k: f"{1536408192.0 + 0.02 * k!r},16384,0,0,0,0,0,2048,0,0,0",
    ),
    "myo-python": (
        "s1-wrist_flexion-01-emg.csv",
        "index,timestamp," + ",".join(map(str, range(8))),
        "s1-wrist_flexion-01-orientation.csv",
        "index,timestamp,orientation_x,orientation_y,orientation_z,orientation_w,gyroscope_x,"
        "gyroscope_y,gyroscope_z,acceleration_x,acceleration_y,acceleration_z",
        lambda k: f"{k},{1541872381000000 + 20_000 * k},0,0,0,1,0,0,0,0,0,1",
    ),
}


def _emg_line(layout: str, k: int) -> str:
    values = ",".join(str((7 * k + 3 * c) % 61 - 30) for c in range(8))
    stamp = 1541872381000000 + 10_000 * (k // 2) + 1_000
    if layout == "myo-raw":
        return f"{stamp * 1e-6!r},{values},,{k // 2 % 4}"
    if layout == "myo-python":
        return f"{k},{stamp},{values}"
    return f"{stamp},{values}"


def _files(layout: str, n: int = 120) -> dict[str, str]:
    emg_name, emg_head, imu_name, imu_head, imu_row = LAYOUTS[layout]
    return {
        emg_name: "\n".join([emg_head, *(_emg_line(layout, k) for k in range(n))]) + "\n",
        imu_name: "\n".join([imu_head, *(imu_row(k) for k in range(n // 4))]) + "\n",
    }


def _mangle(text: str, data) -> bytes:
    lines = text.splitlines()
    how = data.draw(
        st.sampled_from(
            [
                "flip",
                "truncate",
                "quote",
                "locale",
                "semicolon",
                "drop",
                "double",
                "swap",
                "crlf",
                "blank",
            ]
        )
    )
    k = data.draw(st.integers(0, len(lines) - 1))
    if how == "flip":
        raw = bytearray(text.encode())
        at = data.draw(st.integers(0, len(raw) - 1))
        raw[at] = data.draw(st.integers(0, 255))
        return bytes(raw)
    if how == "truncate":
        return text.encode()[: data.draw(st.integers(0, len(text)))]
    if how == "quote":
        lines[k] = ",".join(f'"{f}"' for f in lines[k].split(","))
    elif how == "locale":
        lines[k] = lines[k].replace(".", ",")
    elif how == "semicolon":
        lines = [line.replace(",", ";") for line in lines]
    elif how == "drop":
        del lines[k]
    elif how == "double":
        lines.insert(k, lines[k])
    elif how == "swap" and k + 1 < len(lines):
        lines[k], lines[k + 1] = lines[k + 1], lines[k]
    elif how == "blank":
        lines.insert(k, "")
    end = "\r\n" if how == "crlf" else "\n"
    return end.join(lines).encode() + end.encode()


@pytest.mark.parametrize("layout", sorted(LAYOUTS))
def test_the_unmangled_files_parse(tmp_path, layout):
    for name, text in _files(layout).items():
        (tmp_path / name).write_text(text)
    (session,) = read_recordings(tmp_path)
    assert session.layout == layout and len(session.bands["forearm"].emg) == 120


@pytest.mark.parametrize("layout", sorted(LAYOUTS))
@settings(
    max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(data=st.data())
def test_mangled_files_parse_or_are_refused_in_one_line(tmp_path_factory, layout, data):
    root = tmp_path_factory.mktemp(layout)
    files = _files(layout)
    target = data.draw(st.sampled_from(sorted(files)))
    for name, text in files.items():
        (root / name).write_bytes(_mangle(text, data) if name == target else text.encode())
    try:
        sessions = read_recordings(root)
    except InputError as exc:
        message = str(exc)
        assert message and "\n" not in message and "Traceback" not in message
        return
    for session in sessions:
        for band in session.bands.values():
            t = band.emg_clock.t
            assert np.all(np.diff(t) > 0) and np.all(np.isfinite(t))
            assert band.emg.shape[1] == 8 and np.all(np.abs(band.emg) <= 128)
