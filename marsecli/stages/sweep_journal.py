"""A sweep's journal header and resume rules (:mod:`marsecli.stages.sweep`, its docstring):
what the finished rows depend on, the refusal to resume after any of it changed, and the rows
kept."""

import hashlib
import json
from pathlib import Path

from marsecli import __version__
from marsecli.control import catalogue
from marsecli.errors import InputError
from marsecli.io.artifacts import file_sha256
from marsecli.io.contracts import SWEEP_JOURNAL
from marsecli.io.inputs import read_text
from marsecli.io.jsontext import loads
from marsecli.io.paths import exists, is_file
from marsecli.io.sweeptable import SweepTable, is_journal, read_journal
from marsecli.robot.arm import Arm, arm_to_toml
from marsecli.stages.sweep_grid import seed_text

__all__ = ["journal_header", "resume"]


def _sha256(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


_CHANGES = {
    "tasks": "another grid (other controllers, trajectories, subjects or seeds)",
    "config_text": "another config file text",
    "mpc": "another MPC file",
    "disturbance": "another disturbance model file",
    "wearer_model": "another wearer model file",
    "trajectory_files": "changed trajectory files",
    "robot": "another robot",
    "duration_s": "another --duration",
    "supervised": "another --supervisor",
    "marse_version": "another marse version",
}


def journal_header(
    arm: Arm,
    grid: list[dict],
    config: Path | None,
    mpc: Path | None,
    duration: float | None,
    supervised: bool = True,
    robot: Path | None = None,
    disturbance: Path | None = None,
    wearer_model: Path | None = None,
) -> dict:
    """The journal's header: the grid (with the robot file ``robot`` the arm came from, None
    for the built-in one, and the files of the MPC, the disturbance model and the wearer
    model), what its rows depend on (those files' hashes among it), and the hash of that."""
    specs = {key: sorted({spec[key] for spec in grid}) for key in ("controller", "trajectory")}
    config_text = read_text(Path(config), "config file") if config else ""
    files = {t: file_sha256(Path(t)) for t in specs["trajectory"] if is_file(t)}
    depends = {
        "tasks": _sha256("\n".join(sorted(spec["task"] for spec in grid)).encode()),
        "config_text": _sha256(config_text.encode()),
        "mpc": None if mpc is None else file_sha256(Path(mpc)),
        "trajectory_files": files,
        "robot": _sha256(arm_to_toml(arm).encode()),
        "duration_s": duration,
        "supervised": supervised,
        "marse_version": __version__,
    }
    for key, path in (("disturbance", disturbance), ("wearer_model", wearer_model)):
        if path is not None:  # absent when not given: the hash of a sweep without is unchanged
            depends[key] = file_sha256(Path(path))
    return {
        "schema": SWEEP_JOURNAL.schema,
        "config_hash": _sha256(json.dumps(depends, sort_keys=True).encode()),
        "depends": depends,
        "grid": {
            "controllers": list(dict.fromkeys(s["controller"] for s in grid)),
            "trajectories": list(dict.fromkeys(s["trajectory"] for s in grid)),
            "subjects": list(dict.fromkeys(s["subject"] for s in grid)),
            "seeds": seed_text([s["seed"] for s in grid]),
            "config": None if config is None else str(config),
            "mpc": None if mpc is None else str(mpc),
            "disturbance": None if disturbance is None else str(disturbance),
            "wearer_model": None if wearer_model is None else str(wearer_model),
            "duration_s": duration,
            "supervised": supervised,
            "robot": None if robot is None else str(robot),
        },
        "config_text": config_text,
    }


def _unused(rows: list[dict]) -> set[str]:
    """The model files that none of ``rows`` finished with: a retry of the failed tasks may
    give them (the remedy of an MPC or learned task that failed for want of one)."""
    finished = [catalogue.entry(row["controller"]) for row in rows if not row["error"]]
    needs = {"mpc": lambda e: e.uses_mpc, "disturbance": lambda e: e.learned}
    return {key for key, uses in needs.items() if not any(uses(e) for e in finished)}


def _refuse_changed(out: Path, theirs: dict, ours: dict, retried: list[dict] | None) -> None:
    """Refuse to resume a sweep whose rows depend on something else than this run's; but not a
    retry (``retried``: the rows kept) that only gives model files no finished row used."""
    old = theirs.get("depends") or {}
    keys = [key for key in _CHANGES if old.get(key) != ours["depends"].get(key)]
    if old and retried is not None and set(keys) <= _unused(retried):
        return
    what = "; ".join(_CHANGES[key] for key in keys) or "another configuration"
    if not old:
        what = "unknown settings (its table records no config hash: an older marse wrote it)"
    raise InputError(
        f"{out}: its finished tasks were run with {what}; give --restart to start this sweep "
        "over (its table is replaced when the new one is complete), or another --out"
    )


def resume(
    out: Path, journal: Path, header: dict, restart: bool, retry_failed: bool = False
) -> tuple[dict, int, bool]:
    """The rows already finished (by task), the torn rows dropped, and whether anything but
    the table itself holds them (a journal); with ``retry_failed``, the failed rows may have
    lacked a model file this run gives (:func:`_refuse_changed`)."""
    if exists(journal):
        if restart and is_journal(journal):  # its rows, damaged or not, are not needed
            return {}, 0, True
        theirs, rows, torn = read_journal(journal)
        if theirs.get("config_hash") != header["config_hash"]:
            _refuse_changed(out, theirs, header, rows if retry_failed else None)
        return {row["task"]: row for row in rows}, torn, True  # a later row of a task wins
    if exists(out):
        if restart:
            return {}, 0, True
        table = SweepTable.read(out)
        attrs, rows = table.attrs, table.rows
        if attrs.get("config_hash") != header["config_hash"]:
            try:  # what it depends on, or nothing known when that is not a JSON object
                depends = loads(attrs.get("depends", "{}"), allow_nan=True)
            except json.JSONDecodeError:
                depends = {}
            theirs = {"depends": depends if isinstance(depends, dict) else {}}
            _refuse_changed(out, theirs, header, rows if retry_failed else None)
        return {row["task"]: row for row in rows}, 0, False
    return {}, 0, True
