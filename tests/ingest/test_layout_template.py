"""The starting layout description a file's text gives (``inspect --layout-template``): the text
traits, the device and its table, and the lines left to fill in; the TOML it is written as
reads back as the same tables."""

import tomllib

import pytest
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

from marsecli.errors import InputError
from marsecli.ingest.layout import layout_from_table
from marsecli.ingest.layout_template import layout_template
from marsecli.ingest.template_myo import file_pattern, ignore_patterns
from marsecli.ingest.text_traits import text_traits
from marsecli.io.textout import TomlLine, toml_text

_JOINTS = ("ShoulderRight", "ElbowRight", "WristRight", "HandRight")


def _wide(separator=",", decimal="."):
    names = [f"{j}_{a}" for j in _JOINTS for a in "XYZ"]
    rows = []
    for k in range(40):
        values = [f"{k / 30:.4f}"] + [f"{0.1 * j + 0.001 * k:.4f}" for j in range(8)] + ["2.1"] * 4
        rows.append(separator.join(v.replace(".", decimal) for v in values))
    return [separator.join(["Time", *names]), *rows]


def test_text_traits_of_tabs_semicolons_and_whitespace():
    for separator, name in (("\t", "tab"), (";", ";"), ("   ", "whitespace"), (",", ",")):
        decimal = "," if separator == ";" else "."
        traits = text_traits(_wide(separator, decimal), "f.csv")
        assert (traits.separator, traits.decimal) == (name, decimal)
        assert traits.names[1] == "ShoulderRight_X" and traits.width == 13


def test_text_traits_of_a_preamble_comments_and_two_header_rows():
    lines = [
        "% recorded by our logger",
        "Software : ours, Stream nominal rate : 15",
        "ShoulderRight;;;ElbowRight;;",
        "X;Y;Z;X;Y;Z",
        *[";".join(["0,5"] * 6)] * 5,
    ]
    traits = text_traits(lines, "f.csv")
    assert traits.comment == "%" and traits.skip == 2 and traits.first_line == 5
    assert (traits.joint_row, traits.axis_row) == (1, 2)
    assert traits.names[:4] == ("ShoulderRight X", "ShoulderRight Y", "ShoulderRight Z",
                                "ElbowRight X")  # fmt: skip
    assert traits.meta["Stream nominal rate"] == "15"


def test_a_wide_kinect_header_gives_patterns_time_and_unit():
    made = layout_template(_wide(), "f.csv", "our logger.csv")
    table = made.table()
    assert table["name"] == "our-logger" and table["device"] == "kinect"
    assert table["kinect"]["x"] == "{joint}_X" and table["kinect"]["state"] == "none"
    assert table["time"] == {"column": "Time", "unit": "s"}  # steps of 0.1 s guessed as s
    assert table["kinect"]["position_unit"] == "m"


def test_joint_names_of_the_file_s_own_are_mapped_onto_the_sdk_s():
    lines = ["t,Shoulder_R_x,Shoulder_R_y,Shoulder_R_z,r_elbow_x,r_elbow_y,r_elbow_z",
             *["0.1,0.2,0.3,2.0,0.2,0.3,2.1"] * 5]  # fmt: skip
    made = layout_template(lines, "f.csv", "f")
    kinect = made.table()["kinect"]
    assert kinect["x"] == "{joint}_x"
    assert kinect["names"] == {"Shoulder_R": "ShoulderRight", "r_elbow": "ElbowRight"}
    assert any(f.startswith("[kinect.joints] WristRight: not found") for f in made.fill_in())


def test_columns_no_one_pattern_names_are_given_per_joint():
    lines = ["t,ShoulderRight_X,ShoulderRight_Y,ShoulderRight_Z,"
             "ElbowRight_Position_X,ElbowRight_Position_Y,ElbowRight_Position_Z",
             *["0.1,0.2,0.3,2.0,0.2,0.3,2.1"] * 5]  # fmt: skip
    joints = layout_template(lines, "f.csv", "f").table()["kinect"]["joints"]
    assert joints["ShoulderRight"] == ["ShoulderRight_X", "ShoulderRight_Y", "ShoulderRight_Z"]
    assert joints["ElbowRight"] == [f"ElbowRight_Position_{a}" for a in "XYZ"]


def test_a_headerless_pose_file_is_positional_with_the_rate_to_fill_in():
    row = " ".join(["0.1 0.2 2.5 0.0 0.0 0.0 1.0"] * 25) + " "
    made = layout_template([row] * 10, "p.txt", "p")
    table = made.table()
    assert table["text"]["separator"] == "whitespace"
    assert table["kinect"]["table"] == "positional"
    assert table["kinect"]["fields"] == ["x", "y", "z", "qx", "qy", "qz", "qw"]
    assert "rate" not in table.get("time", {})
    assert "# rate = 30  # no time column: give the frame rate (Hz)" in made.text("p.txt")


def test_a_headerless_gesture_file_gives_emg_columns_a_label_and_labels_to_map():
    rows = [f"{k % 7 - 3},4,-5,6,-7,8,-9,10,{k // 20}" for k in range(60)]
    made = layout_template(rows, "3.txt", "3.txt")
    table = made.table()
    assert (table["device"], table["stream"]) == ("myo", "emg")
    assert table["myo"]["emg"] == [1, 2, 3, 4, 5, 6, 7, 8]
    assert table["myo"]["label"] == 9
    assert "# rate = 200  # no time column: give the sample rate (Hz)" in made.text("3.txt")
    assert '# 0 = "rest"' in made.text("3.txt")  # the labels' movements to give


def test_a_myo_header_gives_the_emg_pattern_and_the_quaternion_order():
    lines = ["timestamp;Electrode 1;Electrode 2;Electrode 3;Electrode 4;Electrode 5;"
             "Electrode 6;Electrode 7;Electrode 8;q_w;q_x;q_y;q_z;Marker"]  # fmt: skip
    lines += [f"{1000 + 5 * k};1;2;3;4;5;6;7;8;1;0;0;0;{k % 2}" for k in range(30)]
    made = layout_template(lines, "f.csv", "f")
    table = made.table()
    assert table["myo"]["emg"] == "Electrode {n}" and table["myo"]["first"] == 1
    # One stream a file: the quaternion beside the EMG is said, in x, y, z, w order, not read.
    assert "quaternion" not in table["myo"]
    assert "label" not in table["myo"]  # the SDK sample's Marker is no gesture label
    assert "not read with stream = 'emg': quaternion q_x, q_y, q_z, q_w" in made.text("f.csv")
    orientation = ["timestamp;q_w;q_x;q_y;q_z", *[f"{20 * k};1;0;0;0" for k in range(30)]]
    table = layout_template(orientation, "f.csv", "f").table()
    assert table["stream"] == "orientation"
    assert table["myo"]["quaternion"] == ["q_x", "q_y", "q_z", "q_w"]
    assert table["time"] == {"column": "timestamp", "unit": "ms"}  # 5 ms a row: 200 Hz


def test_a_table_neither_device_s_is_refused_in_one_line():
    with pytest.raises(InputError, match="neither a Kinect nor a Myo table"):
        layout_template(["a,b,c", "1,2,3", "4,5,6"], "f.csv", "f")


def test_the_toml_written_reads_back_as_the_tables():
    made = layout_template(_wide(), "f.csv", "f")
    assert tomllib.loads(made.text("f.csv")) == made.table()
    odd = {"": [TomlLine("name", 'a "quoted"\x7f\nline', "a note\nwith a break")],
           "kinect.names": [TomlLine("Shoulder R", "ShoulderRight"),
                            TomlLine("x", 1, "to give", fill_in=True)]}  # fmt: skip
    text = toml_text(["heading"], odd)
    assert tomllib.loads(text) == {
        "name": 'a "quoted"\x7f\nline',
        "kinect": {"names": {"Shoulder R": "ShoulderRight"}},
    }
    assert "# x = 1  # to give" in text.splitlines()


def test_a_myo_file_s_pattern_keeps_its_stream_word():
    assert file_pattern("s10_r_1-rock-0-emg.csv") == "{session}-emg.csv"
    assert file_pattern("emg-1541872381.csv") == "emg-{session}.csv"
    assert file_pattern("emg.txt") == "emg.txt"
    assert file_pattern("0-a-24587.csv") is None


def test_a_headerless_row_of_25_joints_and_one_field_more_is_positional():
    row = ",".join(["0.1,0.2,2.5,2"] * 25 + ["0"])
    kinect = layout_template([row] * 10, "f.csv", "f.csv").table()["kinect"]
    assert (kinect["table"], kinect["fields"]) == ("positional", ["x", "y", "z", "state"])


_FIELDS = st.sampled_from(
    ["0", "1", "-3", "2,5", "0.25", "1e3", "Time", "emg1", "ShoulderRight_X", "x", "w", "", "T"]
)
#: Characters a line can hold (read_text refuses NUL; splitlines ends a line at the others).
_CHARACTERS = st.characters(
    blacklist_categories=("Cs",), blacklist_characters="\0\n\r\v\f\x1c\x1d\x1e\x85\u2028\u2029"
)


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    st.lists(
        st.lists(
            st.one_of(_FIELDS, st.text(_CHARACTERS, max_size=6)),
            min_size=1,
            max_size=12,
        ),
        min_size=1,
        max_size=12,
    ),
    st.sampled_from([",", ";", "\t", " "]),
)
@example([["INF"]], ",")  # an infinite field is a number no whole-number check can take
def test_any_text_gives_a_template_that_loads_or_a_refusal(rows, separator):
    lines = [separator.join(r) for r in rows]
    try:
        made = layout_template(lines, "f.csv", "f.csv")
    except InputError:
        return
    assert tomllib.loads(made.text("f.csv")) == made.table()
    layout_from_table(made.table(), "t.toml")  # the template loads


def test_ignore_patterns_never_take_the_file_described():
    unread = ["s1-rock-0-pose.csv", "s1-rock-1-emg.csv", "pose-1541.csv", "notes.txt"]
    got = ignore_patterns("s1-rock-0-emg.csv", "{session}-emg.csv", unread)
    assert got == ["*-1541.csv", "*-pose.csv", "notes.txt"]
    assert ignore_patterns("emg-1541.csv", "emg-{session}.csv", ["pose-1541.csv"]) == [
        "pose-1541.csv"
    ]
