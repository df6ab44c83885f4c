"""No controller's name is spelled outside its catalogue (docs/architecture.md, "Adding a
controller"): an AST scan of every string constant of the package against the catalogue's
names, outside :mod:`marsecli.control.catalogue` and the per-controller module it registers.

A name that also names something else (``mpc``: the tuned MPC's file, a trial's MPC metrics,
a config section) is flagged only where it can mean the controller: compared for equality,
beside another controller's name in a tuple, list or set, or as a parameter's default."""

import ast
from pathlib import Path

import marsecli
from marsecli.control import catalogue

PACKAGE = Path(marsecli.__file__).parent
#: Where the names are declared.
HOMES = {"control/catalogue.py", "control/thesis_controllers.py"}
#: Names that are also the name of a file, section or metric.
AMBIGUOUS = {"mpc"}


def _name(node: ast.AST, names: set[str]) -> str | None:
    if isinstance(node, ast.Constant) and isinstance(node.value, str) and node.value in names:
        return node.value
    return None


def _controller_contexts(tree: ast.AST, names: set[str]) -> set[int]:
    """The ids of the constants where an ambiguous name means a controller."""
    marked: set[int] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Compare) and all(
            isinstance(op, ast.Eq | ast.NotEq) for op in node.ops
        ):
            marked |= {id(n) for n in (node.left, *node.comparators) if _name(n, names)}
        elif isinstance(node, ast.Tuple | ast.List | ast.Set):
            found = [e for e in node.elts if _name(e, names)]
            if len({_name(e, names) for e in found}) >= 2:
                marked |= {id(e) for e in found}
        elif isinstance(node, ast.arguments):
            marked |= {id(d) for d in (*node.defaults, *node.kw_defaults) if d is not None}
    return marked


def _exported(tree: ast.AST) -> set[int]:
    """The ids of the constants of ``__all__`` (a function may share a controller's name)."""
    out: set[int] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Assign | ast.AnnAssign):
            targets = node.targets if isinstance(node, ast.Assign) else [node.target]
            if any(isinstance(t, ast.Name) and t.id == "__all__" for t in targets):
                out |= {id(n) for n in ast.walk(node.value)}
    return out


def controller_literals(source: str, names: set[str]) -> list[tuple[int, str]]:
    """(line, name) of each string constant of ``source`` that spells a controller's name."""
    tree = ast.parse(source)
    marked, exported = _controller_contexts(tree, names), _exported(tree)
    found = []
    for node in ast.walk(tree):
        name = _name(node, names)
        if name is None or id(node) in exported:
            continue
        if name not in AMBIGUOUS or id(node) in marked:
            found.append((node.lineno, name))
    return sorted(found)


def test_the_scan_tells_a_controller_from_a_file_key():
    names = {"smc", "mpc", "mpc-ism"}
    spelled = [
        'x = "smc"', 'if c == "mpc": pass', 'rows = ("mpc", "smc")', 'def f(c="mpc"): pass',
        'TABLE = {"mpc-ism": 1}',
    ]  # fmt: skip
    keys = ['given["mpc"]', '"mpc" in data', 'part("mpc", f)', 'CONFIG = ("plant", "mpc")',
            '__all__ = ["smc"]', '"uses an mpc-ism"']  # fmt: skip
    for line in spelled:
        assert controller_literals(line, names), line
    for line in keys:
        assert not controller_literals(line, names), line


def test_no_controller_name_is_spelled_outside_the_catalogue():
    names = set(catalogue.names())
    found = [
        f"{path.relative_to(PACKAGE)}:{line}: {name}"
        for path in sorted(PACKAGE.rglob("*.py"))
        if str(path.relative_to(PACKAGE)) not in HOMES
        for line, name in controller_literals(path.read_text(), names)
    ]
    assert not found, "controller names outside the catalogue:\n" + "\n".join(found)
