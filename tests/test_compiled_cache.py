"""The Numba cache is keyed by the compiled sources (marsecli.compiled_cache): a compiled caller
sees its callee's new code after only the callee's module changed."""

import os
import subprocess
import sys
import textwrap
from pathlib import Path

from marsecli.compiled_cache import cache_dir, configure

CALLER = """
from numba import njit
from pkg.callee import g

@njit(cache=True)
def f(x):
    return g(x) + 1.0
"""
CALLEE = """
from numba import njit

@njit(cache=True)
def g(x):
    return {factor} * x
"""
RUN = """
import os, sys
from pathlib import Path
sys.path.insert(0, sys.argv[1])
from marsecli.compiled_cache import cache_dir
os.environ["NUMBA_CACHE_DIR"] = str(cache_dir(Path(sys.argv[1], "pkg"), Path(sys.argv[2])))
from pkg.caller import f
print(f(2.0))
"""


def _write(root: Path, factor: float) -> None:
    (root / "pkg").mkdir(exist_ok=True)
    (root / "pkg" / "__init__.py").write_text("")
    (root / "pkg" / "caller.py").write_text(textwrap.dedent(CALLER))
    (root / "pkg" / "callee.py").write_text(textwrap.dedent(CALLEE).format(factor=factor))


def _run(root: Path, cache: Path) -> float:
    done = subprocess.run(
        [sys.executable, "-c", RUN, str(root), str(cache)],
        capture_output=True,
        text=True,
        check=True,
    )
    return float(done.stdout)


def test_a_caller_compiles_again_when_only_its_callees_module_changes(tmp_path):
    _write(tmp_path, 3.0)
    assert _run(tmp_path, tmp_path / "cache") == 7.0
    _write(tmp_path, 5.0)  # caller.py untouched: Numba's own check would keep f's old code
    assert _run(tmp_path, tmp_path / "cache") == 11.0


def test_the_digest_follows_compiled_modules_only(tmp_path):
    _write(tmp_path, 3.0)
    (tmp_path / "pkg" / "plain.py").write_text("X = 1\n")
    first = cache_dir(tmp_path / "pkg", tmp_path)
    (tmp_path / "pkg" / "plain.py").write_text("X = 2\n")
    assert cache_dir(tmp_path / "pkg", tmp_path) == first
    _write(tmp_path, 4.0)
    assert cache_dir(tmp_path / "pkg", tmp_path) != first


def test_a_cache_directory_the_user_set_is_kept(monkeypatch, tmp_path):
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path))
    configure()
    assert os.environ["NUMBA_CACHE_DIR"] == str(tmp_path)
