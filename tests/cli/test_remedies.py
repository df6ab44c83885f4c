"""A library error names the problem; the command line adds the option that fixes it."""

import re
from pathlib import Path

import pytest

import marsecli
from marsecli.cli.remedies import REMEDIES, error_message
from marsecli.control.catalogue import make_controller
from marsecli.errors import InputError
from marsecli.robot.model import build_model


def test_the_command_line_adds_the_option_of_a_remedy():
    assert error_message(InputError("too few samples", remedy="points")) == (
        "too few samples; lower --points"
    )
    assert error_message(InputError("no remedy here")) == "no remedy here"


def test_every_remedy_names_an_option_or_a_command():
    for key, words in REMEDIES.items():
        assert "--" in words or "`marse" in words, key


def test_a_library_error_leaves_the_flag_to_the_command_line(arm):
    with pytest.raises(InputError, match=r"needs a tuned MPC$") as refused:
        make_controller("mpc", build_model(arm), reference=None)
    assert "--" not in str(refused.value) and refused.value.remedy == "mpc"


def test_every_remedy_the_library_gives_has_its_words_on_the_command_line():
    package = Path(marsecli.__file__).parent
    given = {
        key
        for path in package.rglob("*.py")
        for key in re.findall(r'remedy="([a-z_]+)"', path.read_text(encoding="utf-8"))
    }
    assert "points" in given
    assert sorted(given - set(REMEDIES)) == []
    assert sorted(set(REMEDIES) - given) == []
