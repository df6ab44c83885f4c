"""Where a default model is looked for: the current folder, the project holding it, the
checkout; the first that holds it wins."""

from pathlib import Path

import pytest

from marsecli.errors import InputError
from marsecli.io.project import MPC, find_default, is_project, search_folders


def _project(root: Path) -> Path:
    (root / "pipelines").mkdir(parents=True)
    (root / "Makefile").write_text("all:\n")
    return root


def _model(folder: Path) -> Path:
    (folder / "models").mkdir(parents=True, exist_ok=True)
    (folder / "models" / "mpc.h5").write_bytes(b"")
    return (folder / "models" / "mpc.h5").resolve()


def test_the_current_folder_comes_before_the_project_holding_it(tmp_path):
    root = _project(tmp_path / "lab")
    below = root / "a" / "b"
    below.mkdir(parents=True)
    assert is_project(root) and not is_project(below)
    assert search_folders(below)[:2] == [below.resolve(), root.resolve()]
    in_project = _model(root)
    assert find_default(MPC, below) == in_project
    assert find_default(MPC, below).is_absolute()
    assert find_default(MPC, below / "..") == in_project
    here = _model(below)
    assert find_default(MPC, below) == here


def test_a_folder_of_no_project_is_refused_with_where_it_looked(tmp_path, bare_checkout):
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    assert search_folders(elsewhere) == [elsewhere.resolve(), bare_checkout]
    with pytest.raises(InputError, match=r"no tuned MPC given and none at models/mpc\.h5") as no:
        find_default(MPC, elsewhere)
    assert f"(looked in {elsewhere.resolve()}" in str(no.value)
    assert no.value.remedy == MPC.remedy and "--" not in str(no.value)
