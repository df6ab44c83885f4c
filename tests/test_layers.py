"""The package's architecture (docs/architecture.md), enforced: a module imports only from its own
layer or a lower one, packages import each other without cycles, and modules stay small."""

import ast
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
    "marsecli.progress": 0,
    "marsecli.settings": 0,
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
    "marsecli/control/mpc.py": "the tube MPC's per-joint QP solve, (3.76)-(3.82)",
    "marsecli/control/kernels.py": "the same solve's compiled inner loops, step for step",
    "marsecli/robot/feasible.py": "the feasible swivel set of a wrist pose and its projection",
    "marsecli/ingest/kinect_read.py": "one reader that recognises every Kinect v2 layout",
    "marsecli/control/active_set.py": "the dual active-set method on the stacked joint QPs",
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
