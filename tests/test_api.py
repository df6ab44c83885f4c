"""The package's face: ``marsecli`` exports a small documented surface (``__all__``), imported on
first use so that ``import marsecli`` (and every command's start) stays fast, and its example
runs."""

import doctest
import subprocess
import sys

import pytest

import marsecli


def test_every_exported_name_resolves_with_a_docstring():
    for name in marsecli.__all__:
        value = getattr(marsecli, name)
        if name != "__version__":
            assert (value.__doc__ or "").strip(), f"{name} has no docstring"
    assert set(marsecli.__all__) <= set(dir(marsecli))
    with pytest.raises(AttributeError, match="no attribute 'simulat'"):
        _ = marsecli.simulat


def test_importing_the_package_imports_none_of_its_exports():
    """The exports' modules (the stages, Numba's kernels behind them) load on first use."""
    loaded = subprocess.run(
        [sys.executable, "-c", "import sys, marsecli; print(*sorted(sys.modules))"],
        capture_output=True,
        text=True,
        check=True,
    ).stdout.split()
    exports = set(marsecli._PUBLIC.values())
    heavy = [m for m in loaded if m in exports or m.startswith(("marsecli.stages", "numba"))]
    assert heavy == []


def test_the_package_example_runs(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    result = doctest.testmod(marsecli, optionflags=doctest.ELLIPSIS)
    assert result.attempted >= 5 and result.failed == 0
