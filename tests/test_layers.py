"""The package's architecture (docs/architecture.md), enforced: a module imports only from its own
layer or a lower one, packages import each other without cycles, and modules stay small."""

import ast
import importlib
from collections import defaultdict
from pathlib import Path

import marsecli

PACKAGE = Path(marsecli.__file__).parent

#: Layers, bottom to top, by module or package (a package's modules share its layer); every
#: module of marsecli must be named here, so a new one is placed deliberately.
LAYERS: dict[str, int] = {
    # L0 base
    "marsecli": 0,
    "marsecli.__main__": 6,
    "marsecli.errors": 0,
    "marsecli.compiled_cache": 0,
    "marsecli.angles": 0,
    "marsecli.settings": 0,
    "marsecli.results": 0,
    "marsecli.io": 0,
    "marsecli.testpoint": 0,
    "marsecli.startup": 0,
    # L1 domain
    "marsecli.robot": 1,
    "marsecli.human": 1,
    "marsecli.learning": 1,
    "marsecli.swivel": 1,
    "marsecli.wrist": 1,
    "marsecli.disturbance": 1,
    "marsecli.ingest": 1,
    "marsecli.synth": 1,
    "marsecli.trajectories": 1,
    "marsecli.targets": 1,
    "marsecli.tasks": 1,
    # L2 control (may import disturbance, never the reverse)
    "marsecli.control": 2,
    # L3 safety and simulation
    "marsecli.safety": 3,
    "marsecli.sim": 3,
    # L4 report and view
    "marsecli.report": 4,
    "marsecli.view": 4,
    # L5 stages, bench, live
    "marsecli.stages": 5,
    "marsecli.bench": 5,
    "marsecli.live": 5,
    # L6 command line
    "marsecli.cli": 6,
}

MAX_LINES = 400
#: Modules over MAX_LINES because each holds one algorithm that reads best whole.
ONE_ALGORITHM: dict[str, str] = {
    "marsecli/robot/feasible.py": "the feasible swivel set of a wrist pose and its projection",
}


def _modules() -> dict[str, Path]:
    found = {}
    for path in sorted(PACKAGE.rglob("*.py")):
        parts = list(path.relative_to(PACKAGE.parent).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts.pop()
        found[".".join(parts)] = path
    return found


def _layer(module: str) -> tuple[str, int] | None:
    """The entry of :data:`LAYERS` that places ``module`` (the longest matching prefix)."""
    parts = module.split(".")
    for end in range(len(parts), 0, -1):
        key = ".".join(parts[:end])
        if key in LAYERS and (end > 1 or len(parts) == 1):
            return key, LAYERS[key]
    return None


def _imports(module: str, path: Path) -> set[str]:
    """The marsecli modules ``module`` imports, relative imports resolved, at any depth."""
    package = module if path.name == "__init__.py" else module.rpartition(".")[0]
    names = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            names.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                anchor = package.split(".")[: len(package.split(".")) - node.level + 1]
                base = ".".join([*anchor, base] if base else anchor)
            names.add(base)
            names.update(f"{base}.{alias.name}" for alias in node.names)
    known = _modules()
    return {name for name in names if name in known and name != module}


def _package(module: str) -> str:
    key = _layer(module)
    return key[0] if key else module


def test_no_module_imports_from_a_higher_layer():
    violations = [f"{m}: not in the layer table" for m in _modules() if _layer(m) is None]
    for module, path in _modules().items():
        placed = _layer(module)
        for imported in sorted(_imports(module, path)):
            target = _layer(imported)
            if placed and target and target[1] > placed[1]:
                violations.append(f"{module} (L{placed[1]}) imports {imported} (L{target[1]})")
    assert violations == [], "layer violations:\n" + "\n".join(violations)


def test_packages_import_each_other_without_cycles():
    graph: dict[str, set[str]] = defaultdict(set)
    for module, path in _modules().items():
        for imported in _imports(module, path):
            if _package(imported) != _package(module) and _package(module) != "marsecli":
                graph[_package(module)].add(_package(imported))
    cycles = set()

    def visit(node: str, trail: list[str]) -> None:
        for nxt in sorted(graph[node]):
            if nxt in trail:
                cycle = trail[trail.index(nxt) :]
                start = cycle.index(min(cycle))
                cycles.add(" -> ".join([*cycle[start:], *cycle[:start], min(cycle)]))
            else:
                visit(nxt, [*trail, nxt])

    for package in sorted(graph):
        visit(package, [package])
    assert sorted(cycles) == [], "import cycles between packages:\n" + "\n".join(sorted(cycles))


def test_modules_stay_small_unless_they_hold_one_algorithm():
    long = {
        str(path.relative_to(PACKAGE.parent)): n
        for path in _modules().values()
        if (n := len(path.read_text(encoding="utf-8").splitlines())) > MAX_LINES
    }
    unexplained = {path: n for path, n in long.items() if path not in ONE_ALGORITHM}
    assert unexplained == {}, f"modules over {MAX_LINES} lines, not listed: {unexplained}"
    stale = sorted(set(ONE_ALGORITHM) - set(long))
    assert stale == [], f"listed as long but no longer over {MAX_LINES} lines: {stale}"


#: Only io/ touches files (docs/architecture.md): modules elsewhere import none of these …
FILE_IMPORTS = frozenset(
    {
        "fcntl",
        "glob",
        "gzip",
        "h5py",
        "importlib.metadata",
        "importlib.resources",
        "io.open",
        "pickle",
        "scipy.io",
        "shutil",
        "tarfile",
        "tempfile",
        "tomllib",
        "zipfile",
    }
)
#: … call none of these functions of ``os`` and ``os.path`` …
OS_FILE = frozenset(
    "access chmod chown fdopen fstat fsync link listdir lstat makedirs mkdir mkfifo open "
    "readlink remove removedirs rename renames replace rmdir scandir stat statvfs symlink "
    "truncate unlink utime walk".split()
)
OS_PATH = frozenset(
    "exists getatime getctime getmtime getsize isdir isfile islink lexists realpath "
    "samefile".split()
)
#: … no method of these names (those of pathlib, NumPy, matplotlib that reach a file) …
FILE_METHODS = frozenset(
    "buildGeomFromUrdf buildModelFromUrdf chmod exists fromfile genfromtxt hardlink_to imread "
    "imsave is_dir is_file is_symlink iterdir loadmat loadtxt lstat memmap mkdir read_bytes "
    "read_text readlink resolve rglob rmdir samefile savefig savemat savetxt savez "
    "savez_compressed symlink_to to_csv tofile touch unlink write_bytes write_text".split()
)
#: … no ``load``/``save`` of these modules, no ``open`` or ``parse`` of these.
SAVERS = frozenset({"joblib", "np", "numpy", "pickle", "torch"})
OPENERS = frozenset({"bz2", "codecs", "gzip", "io", "lzma"})
PARSERS = frozenset({"ET", "ElementTree"})
#: (module, what) the walk finds outside io/ that touches no file of the user's, and why.
NOT_FILE_ACCESS: dict[tuple[str, str], str] = {
    ("marsecli/live/planner.py", ".unlink()"): "releases the planner's shared-memory block "
    "(multiprocessing.shared_memory), which no path of the user's names",
}


def _imported(node: ast.Import | ast.ImportFrom) -> set[str]:
    if isinstance(node, ast.Import):
        return {alias.name for alias in node.names}
    if node.level:
        return set()
    base = node.module or ""
    return {base} | {f"{base}.{alias.name}" for alias in node.names}


def _file_call(node: ast.Call) -> str | None:
    """What file access the call ``node`` is, told from its shape (None: none)."""
    func = node.func
    if isinstance(func, ast.Name):
        return "open()" if func.id == "open" else None
    if not isinstance(func, ast.Attribute):
        return None
    name, receiver = func.attr, func.value
    module = receiver.id if isinstance(receiver, ast.Name) else None
    if module == "os":
        return f"os.{name}()" if name in OS_FILE else None
    if isinstance(receiver, ast.Attribute) and receiver.attr == "path":
        if isinstance(receiver.value, ast.Name) and receiver.value.id == "os":
            return f"os.path.{name}()" if name in OS_PATH else None
    one_target = len(node.args) == 1 and not node.keywords
    if (
        name in FILE_METHODS
        or (name in ("load", "save") and module in SAVERS)
        # str.replace takes two arguments, datetime.replace keywords; Path.replace one target
        or (name in ("replace", "rename") and one_target and module != "dataclasses")
        or (name in ("stat", "glob") and len(node.args) + len(node.keywords) <= 1)
        # Path.open(mode): marse's own open(arm, limits) methods take no text first
        or (name == "open" and (not node.args or isinstance(node.args[0], ast.Constant)))
        or (name == "open" and module in OPENERS)
        or (name == "parse" and module in PARSERS)
    ):
        return f".{name}()"
    return None


def _file_access(tree: ast.AST) -> list[tuple[int, str]]:
    """Every import of a file module and every call that reaches a file, by line."""
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import | ast.ImportFrom):
            names = _imported(node)
            hit = sorted(n for n in names if n in FILE_IMPORTS or n.split(".")[0] in FILE_IMPORTS)
            if isinstance(node, ast.ImportFrom) and node.module in ("os", "os.path"):
                hit += sorted(a.name for a in node.names if a.name in OS_FILE | OS_PATH)
            found += [(node.lineno, f"import {name}") for name in hit]
        elif isinstance(node, ast.Call) and (what := _file_call(node)):
            found.append((node.lineno, what))
    return found


def test_only_io_touches_files():
    violations, allowed = [], set()
    for module, path in _modules().items():
        if module == "marsecli.io" or module.startswith("marsecli.io."):
            continue
        name = str(path.relative_to(PACKAGE.parent))
        for line, what in _file_access(ast.parse(path.read_text(encoding="utf-8"))):
            if (name, what) in NOT_FILE_ACCESS:
                allowed.add((name, what))
            else:
                violations.append(f"{name}:{line}: {what}")
    assert violations == [], "file access outside marsecli/io/:\n" + "\n".join(violations)
    stale = sorted(set(NOT_FILE_ACCESS) - allowed)
    assert stale == [], f"allowed but no longer found: {stale}"


def test_the_file_access_walk_tells_a_file_call_from_a_lookalike():
    touching = [
        "import h5py", "from importlib import resources", "from os import replace", "open(p)",
        "p.read_text()", "p.replace(q)", "os.stat(p)", "os.path.isfile(p)", "np.load(p)",
        "fig.savefig(p)", "p.open('w')", "p.stat()", "p.glob('*.csv')", "io.open(p)",
        "ET.parse(p)", "pin.buildModelFromUrdf(p)",
    ]  # fmt: skip
    lookalikes = [
        "s.replace('a', 'b')", "dataclasses.replace(x)", "t.replace(tzinfo=UTC)",
        "feed.open(arm, limits)", "os.getpid()", "os.path.join(a, b)", "json.loads(t)",
        "d.items()", "import os", "from io import BytesIO", "ControllerSpec.parse(text)",
        "pin.buildModelFromXML(text)",
    ]  # fmt: skip
    for line in touching:
        assert _file_access(ast.parse(line)), line
    for line in lookalikes:
        assert not _file_access(ast.parse(line)), line


#: Where marse may open a socket, by the library that opens it: each is held to loopback there
#: (docs/architecture.md), so no other module may reach the library around it.
NETWORK_IMPORTS: dict[str, frozenset[str]] = {
    "pylsl": frozenset({"marsecli/live/lsl.py"}),
    "distributed": frozenset({"marsecli/tasks.py"}),
    "dask": frozenset({"marsecli/tasks.py"}),
    "http.server": frozenset({"marsecli/view/serve.py"}),
    "socketserver": frozenset(),
    "socket": frozenset({"marsecli/live/loopback.py"}),
    "zmq": frozenset(),
    "meshcat.servers": frozenset(),
    "tornado": frozenset(),
    "asyncio": frozenset(),
}


def test_sockets_are_opened_only_where_they_are_held_to_loopback():
    found = []
    for path in _modules().values():
        where = str(path.relative_to(PACKAGE.parent))
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.Import | ast.ImportFrom) and not getattr(node, "level", 0):
                for name in _imported(node):
                    library = next(
                        (k for k in NETWORK_IMPORTS if name == k or name.startswith(k + ".")),
                        None,
                    )
                    if library and where not in NETWORK_IMPORTS[library]:
                        found.append(f"{where} imports {name}")
    assert found == [], "network libraries reached outside their one module:\n" + "\n".join(found)


#: The layers below ``stages/`` that read no file: they are given what was read, as objects.
READ_NOTHING = ("marsecli.control", "marsecli.sim", "marsecli.report")
#: The functions of ``io/`` that read a file or look at what is at a path, besides every
#: ``read_*``/``load_*`` and every ``Contract`` (whose ``read`` opens its artifact). Writers,
#: record classes and pure helpers (``require``, ``field``, a ``from_json`` of parsed text) are
#: not readers; nor are ``package_text`` and ``installed_version``, which read marse's own
#: install, no file a command is given or finds.
IO_READERS = frozenset(
    "exists is_file is_folder files_in folders_in open_hdf5 regular_file is_journal "
    "find_default is_project search_folders file_sha256 file_identity input_records "
    "check_own_recording require_own".split()
)


def _is_io(module: str) -> bool:
    return module == "marsecli.io" or module.startswith("marsecli.io.")


def _io_reader(module: str, name: str) -> bool:
    """Whether importing ``name`` from the io module ``module`` imports a reader: one of
    :data:`IO_READERS`, a ``read_*``/``load_*``, a ``Contract``, or a module of io/ whole."""
    from marsecli.io.contracts import Contract

    if f"{module}.{name}" in _modules():
        return True
    value = getattr(importlib.import_module(module), name, None)
    return name.startswith(("read_", "load_")) or name in IO_READERS or isinstance(value, Contract)


def _marse_imports(path: Path) -> list[tuple[int, str, str | None]]:
    """Every import of marsecli by the module at ``path``: (line, module, name imported from
    it, None for ``import module``)."""
    found: list[tuple[int, str, str | None]] = []
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.ImportFrom) and not node.level and node.module:
            found += [(node.lineno, node.module, a.name) for a in node.names]
        elif isinstance(node, ast.Import):
            found += [(node.lineno, a.name, None) for a in node.names]
    return [(line, m, n) for line, m, n in found if m.split(".")[0] == "marsecli"]


def _reads(module: str, name: str | None, reading: set[str]) -> bool:
    """Whether importing ``name`` (None: the module whole) from ``module`` imports a reader:
    of io/ (:func:`_io_reader`), anything of a module that reads files itself (``reading``), or
    a ``read_*``/``load_*`` of any layer."""
    if _is_io(module):
        return name is None or _io_reader(module, name)
    return module in reading or (name or "").startswith(("read_", "load_"))


def _reading_modules() -> set[str]:
    """The modules outside io/ that import a reader of io/ themselves: what they offer comes
    from a file (a recording's session, a model file's contents, a path's targets)."""
    return {
        module
        for module, path in _modules().items()
        if not _is_io(module)
        and any(_is_io(m) and _reads(m, n, set()) for _, m, n in _marse_imports(path))
    }


#: The methods of an io/ record class that go to its file.
RECORD_FILE_METHODS = frozenset({"read", "of_artifact", "write"})


def _record_file_calls(tree: ast.AST) -> list[tuple[int, str]]:
    """Every call ``Name.read(``, ``Name.of_artifact(`` or ``Name.write(`` in ``tree`` on a
    name imported from ``marsecli.io.*`` (or on a record built from it, ``Name(...).write(``):
    (line, ``Name.method``)."""
    from_io = {
        a.asname or a.name
        for node in ast.walk(tree)
        if isinstance(node, ast.ImportFrom) and not node.level and _is_io(node.module or "")
        for a in node.names
    }
    found = []
    for node in ast.walk(tree):
        if not (
            isinstance(node, ast.Call)
            and isinstance(node.func, ast.Attribute)
            and node.func.attr in RECORD_FILE_METHODS
        ):
            continue
        owner = node.func.value  # the class, or a record built from it: ``Name(...).write(``
        owner = owner.func if isinstance(owner, ast.Call) else owner
        if isinstance(owner, ast.Name) and owner.id in from_io:
            found.append((node.lineno, f"{owner.id}.{node.func.attr}"))
    return found


def test_no_file_is_read_below_stages():
    """control/, sim/ and report/ import no reader (:func:`_reads`) and call no record's
    file methods (:func:`_record_file_calls`): the stages read the records and pass objects
    down (docs/architecture.md)."""
    reading = _reading_modules()
    found = []
    for module, path in _modules().items():
        if module.startswith(READ_NOTHING):
            where = str(path.relative_to(PACKAGE.parent))
            found += [
                f"{where}:{line}: {source}{'' if name is None else '.' + name}"
                for line, source, name in _marse_imports(path)
                if _reads(source, name, reading)
            ]
            tree = ast.parse(path.read_text(encoding="utf-8"))
            found += [f"{where}:{line}: {call}(" for line, call in _record_file_calls(tree)]
    assert found == [], "files read below stages/:\n" + "\n".join(found)


def test_the_record_walk_finds_a_record_going_to_its_file():
    source = """
from marsecli.io.trial import TrialRecord as Trial
from marsecli.io.sweeptable import SweepTable
from marsecli.robot.arm import Arm
Trial.read(path)
SweepTable.of_artifact(artifact, path)
SweepTable(rows).write(path)
Arm.read(path)
table.write(path)
"""
    assert sorted(_record_file_calls(ast.parse(source))) == [
        (5, "Trial.read"), (6, "SweepTable.of_artifact"), (7, "SweepTable.write"),
    ]  # fmt: skip


def test_the_reader_walk_tells_a_reader_from_a_record():
    reading = {"marsecli.ingest.myo"}
    readers = [
        ("marsecli.io.contracts", "TRIAL"), ("marsecli.io.paths", "exists"),
        ("marsecli.io.artifacts", "read_artifact"), ("marsecli.io", "paths"),
        ("marsecli.ingest.myo", "MyoSession"), ("marsecli.targets", "read_targets"),
        ("marsecli.io.paths", None),
    ]  # fmt: skip
    others = [
        ("marsecli.io.artifacts", "require"), ("marsecli.io.artifacts", "Artifact"),
        ("marsecli.io.trial", "TrialRecord"), ("marsecli.io.images", "save_png"),
        ("marsecli.io.contracts", "Contract"), ("marsecli.robot.arm", "Arm"),
    ]  # fmt: skip
    for module, name in readers:
        assert _reads(module, name, reading), (module, name)
    for module, name in others:
        assert not _reads(module, name, reading), (module, name)
