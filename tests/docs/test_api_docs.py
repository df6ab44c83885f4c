"""The API reference (docs/api/): Sphinx builds it from the docstrings with no warning, and it
documents exactly the names ``marsecli`` exports."""

import os
import re
import subprocess
import sys
from pathlib import Path

import marsecli

ROOT = Path(__file__).resolve().parents[2]
SOURCE = ROOT / "docs" / "api"
DOCUMENTED = re.compile(r"^\.\. auto(?:class|function|data):: marsecli\.(\w+)$", re.MULTILINE)


def test_the_api_reference_builds_with_no_warning(tmp_path):
    path = os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")])
    built = subprocess.run(
        [sys.executable, "-m", "sphinx", "-W", "-q", "-b", "html", str(SOURCE), str(tmp_path)],
        capture_output=True,
        text=True,
        env={**os.environ, "PYTHONPATH": path},
        cwd=tmp_path,
    )
    assert built.returncode == 0 and "WARNING" not in built.stderr, built.stderr
    page = (tmp_path / "index.html").read_text(encoding="utf-8")
    for name in marsecli.__all__:
        assert f'id="marsecli.{name}"' in page, name


def test_the_reference_documents_exactly_the_exported_names():
    documented = DOCUMENTED.findall((SOURCE / "index.rst").read_text(encoding="utf-8"))
    assert len(documented) == len(set(documented)), documented
    assert sorted(documented) == sorted(marsecli.__all__)
