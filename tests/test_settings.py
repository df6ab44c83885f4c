"""The validation layer: settings built from config tables refuse unknown names with the nearest
valid one, wrong types, non-finite numbers, truncated whole numbers and values out of bounds."""

from dataclasses import dataclass
from typing import Literal

import pytest
from hypothesis import given
from hypothesis import strategies as st

from marsecli.errors import InputError
from marsecli.settings import bounded, build_settings, check_sections, number


@dataclass(frozen=True)
class Example:
    horizon: int = bounded(10, min=1, max=1000)
    lag: float = bounded(0.003, above=0.0)
    friction: tuple[float, ...] = (0.0, 0.0)
    mode: Literal["implicit", "explicit"] = "implicit"
    enabled: bool = True
    limit: float | None = None


def test_valid_tables_build_settings():
    built = build_settings(Example, {"horizon": 20, "lag": 0.01, "friction": [1, 2]}, "[x]")
    assert built == Example(horizon=20, lag=0.01, friction=(1.0, 2.0))
    assert isinstance(built.horizon, int) and isinstance(built.friction[0], float)


@pytest.mark.parametrize(
    ("table", "message"),
    [
        ({"horizn": 5}, r"\[x\]: unknown key 'horizn'; did you mean 'horizon'\?"),
        ({"horizon": 2.5}, r"horizon must be a whole number, not 2.5"),
        ({"horizon": 0}, r"horizon must be at least 1"),
        ({"horizon": 10**8}, r"horizon must be at most 1000"),
        ({"horizon": True}, r"horizon must be a number"),
        ({"lag": 0.0}, r"lag must be greater than 0"),
        ({"lag": float("nan")}, r"lag must be a finite number"),
        ({"lag": "fast"}, r"lag must be a number, not 'fast'"),
        ({"friction": 3}, r"friction must be a list"),
        ({"friction": [1, float("inf")]}, r"friction\[1\] must be a finite number"),
        ({"mode": "implict"}, r"mode = 'implict' is not one of .*did you mean 'implicit'"),
        ({"enabled": 1}, r"enabled must be true or false"),
    ],
)
def test_bad_values_are_refused_with_their_name(table, message):
    with pytest.raises(InputError, match=message):
        build_settings(Example, table, "[x]")


def test_unknown_sections_name_the_nearest():
    with pytest.raises(
        InputError, match=r"c.toml: unknown section \[trail\]; did you mean 'trial'"
    ):
        check_sections({"trail": {}}, ["plant", "trial", "mpc"], "c.toml")


@given(st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.integers(), st.text(),
                 st.booleans(), st.none(), st.lists(st.floats(), max_size=3)))  # fmt: skip
def test_any_value_builds_or_is_refused_in_one_line(value):
    for key in ("horizon", "lag", "friction", "mode", "enabled", "limit"):
        try:
            built = build_settings(Example, {key: value}, "[x]")
        except InputError as exc:
            assert "\n" not in str(exc) and str(exc).startswith("[x]: ")
        else:
            assert getattr(built, key) is not None or key == "limit"


def test_number_checks_one_value():
    assert number(3, "--workers", integer=True, min=1) == 3
    with pytest.raises(InputError, match="--workers must be at least 1, not 0"):
        number(0, "--workers", integer=True, min=1)
    with pytest.raises(InputError, match="--noise must be a finite number, not nan"):
        number(float("nan"), "--noise", min=0)
    with pytest.raises(
        InputError, match=r"^the noise must be at least 0, not -1; valid: >= 0$"
    ) as refused:
        number(-1, "the noise", min=0, remedy="noise")
    assert refused.value.remedy == "noise"
