"""Every example of the README and docs/ runs as written (tests/docs/blocks.py says how a page
marks its blocks): the README's from a project folder as a fresh clone has it, in the default
suite; each page of docs/ in a copy of a project prepared once (a synthetic Kinect session, its
training set and a small swivel GP), under the ``slow`` marker. Where a page shows a command's
output, the shown lines must be printed (numbers within a tolerance), so the docs cannot drift
from the code. Commands run in this process through the console script's own ``run``."""

import contextlib
import io
import json
import re
import shutil
from pathlib import Path

import pytest
import typer

import marsecli
from marsecli.cli import app
from marsecli.cli.app import run
from marsecli.safety.events import EVENTS
from tests.docs.blocks import LANGUAGES, Block, Command, blocks, matches, missing

pytestmark = pytest.mark.xdist_group("docs-examples")

ROOT = Path(marsecli.__file__).parent.parent
README = ROOT / "README.md"
PAGES = sorted((ROOT / "docs").rglob("*.md"))
EVERY_BLOCK = [b for page in [README, *PAGES] for b in blocks(page) if b.language in LANGUAGES]
#: What the pages' examples start from besides a fresh clone's folders (small settings).
PREPARED = [
    "marse synth kinect --subject subject-1 --motion reaching --duration 30 --seed 1 "
    "--out data/raw/kinect/subject-1_reaching.csv",
    "marse ingest kinect data/raw/kinect/subject-1_reaching.csv --split 0.6,0.2 "
    "--out data/processed/swivel.h5",
    "marse train-gp data/processed/swivel.h5 --initial 20 --elite 2 --iterations 100 "
    "--out models/swivel_gp.h5",
]


def fresh_project(folder: Path) -> Path:
    """A project folder as a fresh clone has it: the Makefile, the pipelines' configs and the
    empty output folders (the package itself is the one under test)."""
    folder.mkdir(parents=True, exist_ok=True)
    shutil.copy(ROOT / "Makefile", folder / "Makefile")
    shutil.copytree(ROOT / "pipelines", folder / "pipelines")
    for name in ("data/raw", "data/processed", "models", "reports"):
        (folder / name).mkdir(parents=True, exist_ok=True)
    return folder


def run_command(command: Command, folder: Path, where: str) -> None:
    """Run one ``marse`` command in ``folder`` and check its exit status (1 where the page
    shows an ``error:`` line, else 0) and the output the page shows."""
    assert command.words[0] == "marse", f"{where}: '{command.words[0]}' is not run; mark it"
    out, err = io.StringIO(), io.StringIO()
    with contextlib.chdir(folder), contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = run(list(command.words[1:]))
    printed = out.getvalue() + err.getvalue()
    expected = 1 if any(line.startswith("error:") for line in command.shown) else 0
    said = " ".join(command.words)
    assert code == expected, f"{where}: `{said}` exited {code}:\n{printed}"
    absent = missing(command.shown, printed)
    assert not absent, f"{where}: `{said}` did not print {absent}; it printed:\n{printed}"
    if command.stdout_to:
        (folder / command.stdout_to).write_text(out.getvalue(), encoding="utf-8")


def run_block(block: Block, folder: Path) -> None:
    """Run a block's commands (or its script, or write its file) in ``folder``."""
    if block.not_run is not None:
        return
    if block.file is not None:
        (folder / block.file).write_text(block.text, encoding="utf-8")
    elif block.language == "python":
        with contextlib.chdir(folder), contextlib.redirect_stdout(io.StringIO()):
            exec(compile(block.text, block.where, "exec"), {"__name__": "__main__"})
    for command in block.commands:
        run_command(command, folder, block.where)


def run_page(page: Path, folder: Path) -> None:
    for block in blocks(page):
        run_block(block, folder)


def _leaf(words: tuple[str, ...]) -> tuple[object, str]:
    """The (typer) command a ``marse …`` line names, and its name as typed."""
    command = typer.main.get_command(app)
    name = "marse"
    for word in words[1:]:
        if not hasattr(command, "commands") or word not in command.commands:
            break
        command, name = command.commands[word], f"{name} {word}"
    return command, name


def test_every_block_is_run_or_says_why():
    assert len(EVERY_BLOCK) > 20, "the pages have examples"
    for block in EVERY_BLOCK:
        if block.not_run is not None:
            assert block.not_run, f"{block.where}: `not run` without a reason"
        else:
            for command in block.commands:
                assert command.words[0] == "marse", f"{block.where}: mark it `not run: why`"


def test_every_command_shown_has_the_options_it_uses():
    """Run or not, every ``marse`` line of every page names a command that exists, with
    options that command has."""
    for block in EVERY_BLOCK:
        for command in block.commands:
            if command.words[0] != "marse":
                continue
            leaf, name = _leaf(command.words)
            assert not hasattr(leaf, "commands"), f"{block.where}: `{name}` needs a command"
            options = {o for p in leaf.params for o in (*p.opts, *p.secondary_opts)}
            flags = [w for w in command.words if w.startswith(("--", "[--"))]
            used = {w.split("=")[0].strip("[]|") for w in flags}
            assert used <= options, f"{block.where}: `{name}` has no {sorted(used - options)}"


def test_every_relative_link_of_every_page_resolves():
    """tests/test_docs.py checks docs/*.md; this, the pages below it too (the how-to pages)."""
    for page in [README, *PAGES]:
        for link in re.findall(r"\]\(([^)#]+)\)", page.read_text(encoding="utf-8")):
            if "://" not in link:
                assert (page.parent / link).resolve().exists(), f"{page.name}: {link}"


@pytest.mark.parametrize(
    ("shown", "printed", "same"),
    [
        ("steps: 4001, mean RMS 0.0124 rad", "steps: 4001, mean RMS 0.01236 rad", True),
        ("out: t.h5, steps: 4001", "out: t.h5, steps: 2001", False),
        ("step … median", "step 0.011 ms median", True),
        ("mean RMS 1.24e-2 rad", "mean  RMS  0.0124 rad", True),
        ("mean RMS 0.0124 rad", "mean RMS 0.0124 deg", False),
        ("frames: 378, out: k.csv", "frames: 378, out: k.csv, truth: k.truth.h5", False),
        ("frames: 378, …", "frames: 378, out: k.csv, truth: k.truth.h5", True),
    ],
)
def test_a_shown_line_matches_what_is_printed_within_the_tolerance(shown, printed, same):
    assert matches(shown, printed) is same


def test_a_page_is_read_as_its_reader_sees_it(tmp_path):
    page = tmp_path / "page.md"
    page.write_text(
        "<!-- not run: a synopsis -->\n```sh\nmarse simulate … --out T.h5  # a trial\n```\n"
        "<!-- file: a.csv -->\n```csv\nt,q1\n```\n"
        "```console\n$ marse model show \\\n    --toml > ARM.toml\n$ marse fk Q.csv --out T.csv\n"
        "5 of 5 …\nerror: …\n```\n",
        encoding="utf-8",
    )
    synopsis, table, session = blocks(page)
    assert synopsis.not_run == "a synopsis"
    assert synopsis.commands[0].words == ("marse", "simulate", "…", "--out", "T.h5")
    assert (table.file, table.text) == ("a.csv", "t,q1\n")
    show, fk = session.commands
    assert (show.words, show.stdout_to, show.shown) == (
        ("marse", "model", "show", "--toml"),
        "ARM.toml",
        (),
    )
    assert fk.shown == ("5 of 5 …", "error: …")


def test_the_readme_runs_as_written(tmp_path):
    """The README's examples, the first five minutes and the Python among them, from a fresh
    clone's folder."""
    readme = [b for b in blocks(README) if b.language in LANGUAGES and b.not_run is None]
    assert any(b.language == "python" for b in readme), "the README's From Python is run"
    assert sum(len(b.commands) for b in readme) >= 7, "synth to view"
    run_page(README, fresh_project(tmp_path / "clone"))


def printed_json(folder: Path, *args: str) -> dict:
    out = io.StringIO()
    with contextlib.chdir(folder), contextlib.redirect_stdout(out):
        assert run([*args, "--json"]) == 0
    return json.loads(out.getvalue())


def test_the_glossary_names_every_metric_evaluate_gives_and_every_event(tmp_path):
    """A supervised fixed-time trial has every group of metrics but the MPC's: each of its keys
    (and of its groups) is in docs/glossary.md, as is every supervisor event code."""
    glossary = (ROOT / "docs" / "glossary.md").read_text(encoding="utf-8")
    folder = fresh_project(tmp_path / "project")
    trial = ["--trajectory", "elbow-flexion", "--duration", "0.5", "--supervisor"]
    printed_json(folder, "simulate", "--controller", "fxt-sta-ppc", *trial, "--out", "t.h5")
    row = printed_json(folder, "evaluate", "t.h5")["trials"]["t.h5"]
    keys = {k for k, v in row.items() for k in [k, *(v if isinstance(v, dict) else ())]}
    assert {"drive", "funnel", "supervisor", "hf_share_total"} <= keys
    absent = sorted(k for k in keys | set(EVENTS) if f"`{k}`" not in glossary)
    assert absent == [], f"docs/glossary.md does not name {absent}"


@pytest.fixture(scope="module")
def prepared(tmp_path_factory) -> Path:
    folder = fresh_project(tmp_path_factory.mktemp("prepared"))
    for line in PREPARED:
        run_command(Command(tuple(line.split())), folder, "PREPARED")
    return folder


@pytest.mark.slow
@pytest.mark.timeout(1800)
@pytest.mark.parametrize(
    "page",
    [p for p in PAGES if any(b.not_run is None and b.language in LANGUAGES for b in blocks(p))],
    ids=lambda p: str(p.relative_to(ROOT / "docs")),
)
def test_a_page_runs_as_written(page, prepared, tmp_path):
    folder = tmp_path / "project"
    shutil.copytree(prepared, folder)
    run_page(page, folder)
