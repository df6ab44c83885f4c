"""Myo ingest: the layouts, quaternion order from the header, the raw samples kept as written,
labels, one armband, several sessions, refusals."""

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from marsecli.errors import InputError
from marsecli.ingest.myo import EMG_RATE, emg_windows, read_recordings, read_session
from marsecli.io.artifacts import read_artifact
from marsecli.stages.myo import ingest_myo, synth_myo
from marsecli.wrist.emg import MOVEMENTS

T0_US = 1_700_000_000_000_000
QUAT = {
    "upperarm": Rotation.from_euler("xyz", [10, 20, 30], degrees=True),
    "forearm": Rotation.from_euler("z", 45, degrees=True),
}


def _emg_rows(n=800, seed=0):
    """EMG in pairs sharing a timestamp every 10 ms (Myo SDK), as the Data Capture app writes."""
    rng = np.random.default_rng(seed)
    stamps = T0_US + 10_000 * (np.arange(n) // 2)
    values = rng.integers(-100, 100, (n, 8))
    return stamps, values


def _data_capture(
    folder, *, quat_norm=1.0, emg_value=None, header="timestamp,x,y,z,w", labels=True
):
    for band in ("upperarm", "forearm"):
        sub = folder / band
        sub.mkdir(parents=True)
        stamps, values = _emg_rows()
        if emg_value is not None and band == "forearm":
            values[5, 3] = emg_value
        lines = ["timestamp," + ",".join(f"emg{i}" for i in range(1, 9))]
        lines += [f"{t}," + ",".join(map(str, v)) for t, v in zip(stamps, values, strict=True)]
        (sub / "emg-1700000000.csv").write_text("\r\n".join(lines) + "\r\n", newline="")
        x, y, z, w = QUAT[band].as_quat()
        order = dict(zip("xyzw", (x, y, z, w), strict=True))
        cols = header.split(",")[1:]
        rows = [header]
        for k in range(200):
            scale = quat_norm if (band == "forearm" and k == 7) else 1.0
            values = [order.get(c[-1], order["xyzw"[j]]) * scale for j, c in enumerate(cols)]
            rows.append(f"{T0_US + 20_000 * k}," + ",".join(f"{v:.8f}" for v in values))
        (sub / "orientation-1700000000.csv").write_text("\n".join(rows) + "\n")
    if labels:
        (folder / "labels.csv").write_text(
            "start_us,end_us,movement\n"
            f"{T0_US},{T0_US + 2_000_000},rest\n"
            f"{T0_US + 2_000_000},{T0_US + 4_000_000},pronation\n"
        )


def test_data_capture_layout(tmp_path):
    _data_capture(tmp_path)
    session = read_session(tmp_path)
    fore = session.bands["forearm"]
    np.testing.assert_allclose(np.diff(fore.emg_t), 1 / EMG_RATE, atol=1e-6)  # float64 epoch s
    for band, rot in QUAT.items():
        got = Rotation.from_quat(session.bands[band].quat)
        assert np.degrees((got * rot.inv()).magnitude()).max() < 1e-5
    # The samples are the file's, in its order; each is no later than its packet's stamp and
    # the second of every pair is exactly at it (the anchor is tight).
    stamps, values = _emg_rows()
    np.testing.assert_array_equal(fore.emg, values)
    assert np.all(fore.emg_t <= stamps * 1e-6 + 1e-6)
    np.testing.assert_allclose(fore.emg_t[1::2], stamps[1::2] * 1e-6, atol=1e-6)
    windows = emg_windows(fore.emg_t, fore.emg, session.labels, 40, 10)
    assert set(np.unique(windows["label"])) <= {-1, 0, MOVEMENTS.index("pronation")}


@pytest.mark.parametrize("header", ["timestamp,w,x,y,z", "timestamp,x,y,z,w", "timestamp,z,w,y,x"])
def test_component_order_comes_from_the_header(tmp_path, header):
    _data_capture(tmp_path, header=header)
    session = read_session(tmp_path)
    got = Rotation.from_quat(session.bands["upperarm"].quat[0])
    assert np.degrees((got * QUAT["upperarm"].inv()).magnitude()) < 1e-5


def test_myo_raw_layout_w_first_in_seconds(tmp_path):
    for band in ("upperarm", "forearm"):
        sub = tmp_path / band
        sub.mkdir()
        stamps, values = _emg_rows()
        rows = ["timestamp," + ",".join(f"emg{i}" for i in range(1, 9)) + ",moving"]
        rows += [
            f"{t * 1e-6:.6f}," + ",".join(map(str, v)) + ",0"
            for t, v in zip(stamps, values, strict=True)
        ]
        (sub / "emg.csv").write_text("\n".join(rows) + "\n")
        x, y, z, w = QUAT[band].as_quat()
        imu = ["timestamp,ori_w,ori_x,ori_y,ori_z,accel_1,accel_2,accel_3,gyro_1,gyro_2,gyro_3"]
        imu += [
            f"{(T0_US + 20_000 * k) * 1e-6:.6f},{w},{x},{y},{z},0,0,1,0,0,0" for k in range(200)
        ]
        (sub / "imu.csv").write_text("\n".join(imu) + "\n")
    session = read_session(tmp_path)
    got = Rotation.from_quat(session.bands["forearm"].quat)
    assert np.degrees((got * QUAT["forearm"].inv()).magnitude()).max() < 1e-5
    assert session.labels is None and session.layout == "myo-raw"
    assert "already scaled" in session.bands["forearm"].notes[0]


def test_synthetic_imu_reproduces_the_segment_orientations(tmp_path):
    """R_W^T q R_mount^T recovers the true segment frames within the 0.3 deg orientation noise."""
    synth_myo(tmp_path / "s", subject="subject-ch45", script="mirror", seed=2)
    session = read_session(tmp_path / "s")
    truth = read_artifact(tmp_path / "s" / "truth.h5", "marse.myo-truth/1")
    t_true = truth.data["imu_t"] + 1_704_067_200.0 + 3600.0 * 2  # the synthetic clock of seed 2
    for band in ("upperarm", "forearm"):
        idx = np.clip(np.searchsorted(t_true, session.imu_t), 0, len(t_true) - 1)
        world, mount = truth.data["world"], truth.data[f"{band}/mount"]
        measured = Rotation.from_quat(session.quat[band]).as_matrix()
        segment = world.T @ measured @ mount.T
        error = Rotation.from_matrix(
            np.swapaxes(truth.data[f"{band}/segment"][idx], 1, 2) @ segment
        )
        assert np.degrees(np.median(error.magnitude())) < 1.5
        assert np.degrees(np.percentile(error.magnitude(), 95)) < 5.0


def test_enough_windows_for_the_thesis_emg_set(tmp_path):
    """The default training script gives at least 500 labelled windows per movement (T5.2)."""
    synth_myo(tmp_path / "train", subject="subject-ch45", script="emg-training", seed=0)
    summary = ingest_myo([tmp_path / "train"], tmp_path / "emg.h5", seed=0)
    assert min(summary["per_class"].values()) >= 500
    emg = read_artifact(tmp_path / "emg.h5", "marse.emg/1")
    assert emg.data["windows/wl_mav"].shape[1] == 16
    assert emg.attrs["synthetic"] is True and emg.attrs["recordings"][0]["seed"] == "0"
    n = len(emg.data["windows/label"])
    parts = [emg.data[f"split/{k}"] for k in ("train", "val", "test")]
    assert len(np.intersect1d(parts[0], parts[2])) == 0 and max(p.max() for p in parts) < n
    assert len(parts[0]) / sum(map(len, parts)) == pytest.approx(0.7, abs=0.01)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"quat_norm": 0.8}, r"orientation-1700000000.csv:9: quaternion norm 0.8000 is not 1"),
        ({"emg_value": 200}, r"emg-1700000000.csv:7: column emg4: 200 is not raw EMG"),
        ({"header": "timestamp,a,b,c,d"}, r":1: unknown layout"),
    ],
)
def test_bad_sessions(tmp_path, kwargs, message):
    _data_capture(tmp_path, **kwargs)
    with pytest.raises(InputError, match=message):
        read_session(tmp_path)


def test_labels_must_cover_the_emg(tmp_path):
    _data_capture(tmp_path)
    (tmp_path / "labels.csv").write_text(
        f"start_us,end_us,movement\n{T0_US},{T0_US + 2_000_000},rest\n"
    )
    with pytest.raises(
        InputError, match=r"labels.csv:2: labels cover .* label the whole recording"
    ):
        read_session(tmp_path)
    (tmp_path / "labels.csv").write_text(
        f"start_us,end_us,movement\n{T0_US},{T0_US + 4_000_000},waving\n"
    )
    with pytest.raises(
        InputError, match=r"labels.csv:2: column movement: unknown movement 'waving'"
    ):
        read_session(tmp_path)


def test_empty_and_truncated_files(tmp_path):
    _data_capture(tmp_path)
    emg = tmp_path / "forearm" / "emg-1700000000.csv"
    text = emg.read_text()
    emg.write_text(text[: len(text) // 2 - 7])
    with pytest.raises(
        InputError, match=r"emg-1700000000.csv:\d+: \d fields where the header has 9"
    ):
        read_session(tmp_path)
    emg.write_text("")
    with pytest.raises(InputError, match=r"emg-1700000000.csv:1: empty file"):
        read_session(tmp_path)
    (tmp_path / "forearm" / "emg-1700000000.csv").unlink()
    with pytest.raises(InputError, match="no EMG file"):
        read_session(tmp_path)


def test_accelerometer_and_gyroscope_are_read(tmp_path):
    """The synthetic accelerometer measures gravity (1 g); the gyroscope integrates to the turn
    between orientation samples."""
    synth_myo(tmp_path / "s", subject="subject-ch45", script="mirror", seed=3)
    band = read_session(tmp_path / "s").bands["forearm"]
    np.testing.assert_allclose(np.linalg.norm(band.accel[1], axis=1), 1.0, atol=1e-3)
    rotation = Rotation.from_quat(band.quat)
    step = (rotation[:-1].inv() * rotation[1:]).magnitude()
    rate = np.linalg.norm(np.radians(band.gyro[1][:-1]), axis=1) / 50.0
    assert np.median(np.abs(step - rate)) < np.radians(1.0)


def _one_band(folder, stamp, seed=0, labels=True):
    """One armband's Myo Data Capture files in ``folder`` (as every real recording found)."""
    folder.mkdir(parents=True, exist_ok=True)
    stamps, values = _emg_rows(seed=seed)
    stamps = stamps - T0_US + stamp * 1_000_000
    lines = ["timestamp," + ",".join(f"emg{i}" for i in range(1, 9))]
    lines += [f"{t}," + ",".join(map(str, v)) for t, v in zip(stamps, values, strict=True)]
    (folder / f"emg-{stamp}.csv").write_text("\n".join(lines) + "\n")
    x, y, z, w = QUAT["forearm"].as_quat()
    t_imu = stamp * 1_000_000 + 20_000 * np.arange(200)
    (folder / f"orientation-{stamp}.csv").write_text(
        "timestamp,x,y,z,w\n" + "".join(f"{t},{x},{y},{z},{w}\n" for t in t_imu)
    )
    (folder / f"orientationEuler-{stamp}.csv").write_text(
        "timestamp,roll,pitch,yaw\n" + "".join(f"{t},0.1,0.2,0.3\n" for t in t_imu)
    )
    for kind in ("accelerometer", "gyro"):
        (folder / f"{kind}-{stamp}.csv").write_text(
            "timestamp,x,y,z\n" + "".join(f"{t},0,0,1\n" for t in t_imu)
        )
    if labels:
        t0 = stamp * 1_000_000
        (folder / f"labels-{stamp}.csv").write_text(
            f"start_us,end_us,movement\n{t0},{t0 + 4_000_000},rest\n"
        )
    return values


def test_one_armband_folder_trains_the_classifier_and_not_the_mirror(tmp_path):
    values = _one_band(tmp_path / "rec", 1541872381)
    session = read_session(tmp_path / "rec")
    assert list(session.bands) == ["forearm"]
    np.testing.assert_array_equal(session.bands["forearm"].emg, values)
    ignored = dict(session.ignored)
    assert (
        "derives from the quaternion"
        in ignored[str(tmp_path / "rec" / "orientationEuler-1541872381.csv")]
    )
    assert all("orientationEuler" not in p.name for p in session.files)
    summary = ingest_myo([tmp_path / "rec"], tmp_path / "emg.h5")
    assert summary["labelled"] > 0
    emg = read_artifact(tmp_path / "emg.h5", "marse.emg/1")
    paths = {p["path"] for p in emg.inputs}
    assert str(tmp_path / "rec" / "emg-1541872381.csv") in paths
    assert not any("orientationEuler" in p for p in paths)
    with pytest.raises(InputError, match="the mirror loop needs two armbands"):
        read_session(tmp_path / "rec", need=("upperarm", "forearm"))


def test_several_sessions_in_one_folder(tmp_path):
    first = _one_band(tmp_path / "rec", 1541872381)
    second = _one_band(tmp_path / "rec", 1541872950, seed=1)
    with pytest.raises(InputError, match=r"2 sessions \(1541872381, 1541872950\)") as refused:
        read_recordings(tmp_path / "rec")
    assert refused.value.remedy == "session"
    with pytest.raises(InputError, match="no session '123'; sessions here: 1541872381, 1541872950"):
        read_recordings(tmp_path / "rec", session="123")
    session = read_session(tmp_path / "rec", session="1541872950")
    np.testing.assert_array_equal(session.bands["forearm"].emg, second)
    assert not np.array_equal(first, second)
    assert all("1541872381" not in p.name for p in session.files)  # only files read are inputs
    assert any("another session" in r for _, r in session.ignored)
    # A file stands for its session.
    by_file = read_session(tmp_path / "rec" / "emg-1541872381.csv")
    np.testing.assert_array_equal(by_file.bands["forearm"].emg, first)
    ingest_myo([tmp_path / "rec"], tmp_path / "emg.h5", session="1541872950")
    inputs = read_artifact(tmp_path / "emg.h5", "marse.emg/1").inputs
    assert inputs and all("1541872381" not in p["path"] for p in inputs)


def test_an_ingest_that_keeps_nothing_is_refused(tmp_path):
    _one_band(tmp_path / "rec", 1541872381)
    with pytest.raises(
        InputError, match=r"no window of 900 samples to keep .* 800 samples.*nothing written"
    ):
        ingest_myo([tmp_path / "rec"], tmp_path / "emg.h5", window=900)
    assert not (tmp_path / "emg.h5").exists()


def test_myo_raw_int16_imu_is_scaled(tmp_path):
    sub = tmp_path / "rec"
    sub.mkdir()
    stamps, values = _emg_rows()
    rows = ["timestamp," + ",".join(f"emg{i}" for i in range(1, 9)) + ",moving,characteristic_num"]
    rows += [
        f"{float(t) * 1e-6!r}," + ",".join(map(str, v)) + ",,2"
        for t, v in zip(stamps, values, strict=True)
    ]
    (sub / "2018-09-08T14:03:12_emg.csv").write_text("\n".join(rows) + "\n")
    x, y, z, w = np.rint(QUAT["forearm"].as_quat() * 16384).astype(int)
    imu = ["timestamp,ori_w,ori_x,ori_y,ori_z,accel_1,accel_2,accel_3,gyro_1,gyro_2,gyro_3"]
    imu += [
        f"{(T0_US + 20_000 * k) * 1e-6!r},{w},{x},{y},{z},0,0,2048,16,0,-32" for k in range(200)
    ]
    (sub / "2018-09-08T14:03:12_imu.csv").write_text("\n".join(imu) + "\n")
    band = read_session(sub).bands["forearm"]
    assert "raw int16" in band.notes[0]
    np.testing.assert_allclose(band.accel[1][0], [0, 0, 1.0])
    np.testing.assert_allclose(band.gyro[1][0], [1.0, 0, -2.0])
    got = Rotation.from_quat(band.quat)
    assert np.degrees((got * QUAT["forearm"].inv()).magnitude()).max() < 0.01
    np.testing.assert_array_equal(band.emg, values)


def _gesture_file(folder, key, meta=None, n=200):
    folder.mkdir(parents=True, exist_ok=True)
    stamps, values = _emg_rows(n)
    rows = ["index,timestamp," + ",".join(map(str, range(8)))]
    rows += [
        f"{k},{t}," + ",".join(map(str, v))
        for k, (t, v) in enumerate(zip(stamps, values, strict=True))
    ]
    (folder / f"{key}-emg.csv").write_text("\n".join(rows) + "\n")
    if meta is not None:
        (folder / f"{key}-meta.yaml").write_text(meta)
    return values


def test_gesture_files_are_labelled_from_meta_or_name(tmp_path):
    _gesture_file(
        tmp_path, "s1-flexion-01", "gesture: wrist_flexion  # the SDK's name\narm: left\n"
    )
    _gesture_file(tmp_path, "s1-pronation-01")  # no meta: the name says it
    sessions = read_recordings(tmp_path)
    got = {s.key: MOVEMENTS[int(s.labels[2][0])] for s in sessions}
    assert got == {"s1-flexion-01": "wrist_flexion", "s1-pronation-01": "pronation"}
    assert sessions[0].meta["arm"] == "left"
    assert tmp_path / "s1-flexion-01-meta.yaml" in sessions[0].files
    (tmp_path / "s1-pronation-01-meta.yaml").write_text("gesture: supination\n")
    with pytest.raises(InputError, match="gesture 'supination' but the file name says 'pronation'"):
        read_recordings(tmp_path)


def test_gesture_names_of_ones_own(tmp_path):
    _gesture_file(tmp_path, "s1-fist-01")
    _gesture_file(tmp_path, "s1-open-01")
    with pytest.raises(InputError, match=r"no gesture; expected one of rest, ") as refused:
        read_recordings(tmp_path)
    assert refused.value.remedy == "gestures"
    mapped = read_recordings(
        tmp_path, gestures={"fist": "wrist_flexion", "open": "wrist_extension"}
    )
    assert [MOVEMENTS[int(s.labels[2][0])] for s in mapped] == ["wrist_flexion", "wrist_extension"]
    own = ingest_myo([tmp_path], tmp_path / "own.h5", classes=("fist", "open"))
    assert own["per_class"] == {"fist": 16, "open": 16}  # 17 windows, the first primes
    assert read_artifact(tmp_path / "own.h5", "marse.emg/1").attrs["classes"] == ["fist", "open"]
    from marsecli.stages.emg import train as train_emg

    with pytest.raises(InputError, match=r"own.h5: its classes are fist, open; the T5.2"):
        train_emg(tmp_path / "own.h5", tmp_path / "cnn.h5")
    assert not (tmp_path / "cnn.h5").exists()


def test_gestures_mapping_some_ingests_those_and_leaves_the_others_out(tmp_path):
    for key in ("s1-fist-01", "s1-open-01", "s1-pronation-01"):
        _gesture_file(tmp_path, key)
    _gesture_file(tmp_path, "s1-peace-01", "gesture: peace\n")
    got = ingest_myo(
        [tmp_path], tmp_path / "e.h5", gestures={"fist": "wrist_flexion", "open": "wrist_extension"}
    )
    assert {k for k, n in got["per_class"].items() if n} == {
        "wrist_flexion",
        "wrist_extension",
        "pronation",  # its own name, one of the movements the refusal lists
    }
    assert got["left_out"] == [
        f"{tmp_path} (session s1-peace-01): gesture 'peace' is neither in --gestures nor a class"
    ]
    with pytest.raises(InputError, match=r"--gestures fist=flex: 'flex' is none of the classes"):
        ingest_myo([tmp_path], tmp_path / "f.h5", gestures={"fist": "flex"})
    _gesture_file(tmp_path / "only", "s1-peace-01", "gesture: peace\n")
    with pytest.raises(InputError, match=r"maps the gesture of no recording of 1 "):
        ingest_myo([tmp_path / "only"], tmp_path / "f.h5", gestures={"thumb": "rest"})
    assert not (tmp_path / "f.h5").exists()


def test_a_gap_beyond_max_gap_is_refused_and_a_shorter_one_splits(tmp_path):
    folder = tmp_path / "rec"
    _one_band(folder, 1541872381)
    path = folder / "emg-1541872381.csv"
    lines = path.read_text().splitlines()
    path.write_text("\n".join(lines[:401] + lines[461:]) + "\n")  # 60 samples (0.3 s) lost
    with pytest.raises(
        InputError, match=r"emg-1541872381.csv:402: the EMG stamps run 0.300 s ahead .* 0.25 s"
    ) as refused:
        read_session(folder, max_gap=0.25)
    assert refused.value.remedy == "max_gap"
    clock = read_session(folder).bands["forearm"].emg_clock
    assert clock.gaps[0]["samples"] == 60 and clock.gaps[0]["line"] == 402
    assert clock.starts.tolist() == [0, 400]
    assert np.all(np.diff(clock.t) > 0)
