"""The joint count has a name: no bare 7, 14 (the state, 2 × 7) or 21 (3 × 7) where a shape, a
loop over the joints or a size check means it; ``N_JOINTS`` of :mod:`marsecli.robot.arm` says it
(issue 19)."""

import ast
from pathlib import Path

import marsecli

PACKAGE = Path(marsecli.__file__).parent
#: The joint count and its multiples that the package uses as sizes.
COUNTS = (7, 14, 21)
#: Calls whose integer arguments are sizes, counts or diagonal offsets.
SIZED_CALLS = {
    "arange", "broadcast_to", "choice", "diag", "empty", "eye", "full", "integers", "normal",
    "ones", "range", "repeat", "reshape", "tile", "uniform", "zeros",
}  # fmt: skip
#: Modules allowed their literals, and why.
ALLOWED: dict[str, str] = {
    "io/sweeptable.py": "layer 0: io may not import robot.arm, where N_JOINTS lives",
    "io/tables.py": "layer 0: io may not import robot.arm, where N_JOINTS lives",
}


def _name(call: ast.Call) -> str:
    func = call.func
    return func.attr if isinstance(func, ast.Attribute) else getattr(func, "id", "")


def _up(parents: dict, node: ast.AST) -> ast.AST | None:
    """The node holding ``node``, through a keyword argument to its call."""
    parent = parents.get(node)
    return parents[parent] if isinstance(parent, ast.keyword) else parent


def bare_counts(source: str) -> list[int]:
    """Lines of ``source`` with a joint count as a size: an argument of a sizing call, an entry
    of a shape tuple (passed, compared or concatenated), a comparison, a slice bound, a
    repetition ``(x,) * 7`` or a parameter's default."""
    tree = ast.parse(source)
    parents = {child: node for node in ast.walk(tree) for child in ast.iter_child_nodes(node)}
    found = []
    for node in ast.walk(tree):
        if not (isinstance(node, ast.Constant) and type(node.value) is int):
            continue
        if node.value not in COUNTS:
            continue
        parent, above = _up(parents, node), _up(parents, parents[node])
        sized = (
            isinstance(parent, ast.Slice | ast.Compare | ast.arguments)
            or (isinstance(parent, ast.Call) and _name(parent) in SIZED_CALLS)
            or (
                isinstance(parent, ast.Tuple | ast.List)
                and isinstance(above, ast.Call | ast.Compare | ast.BinOp)
            )
            or (
                isinstance(parent, ast.BinOp)
                and isinstance(parent.op, ast.Mult)
                and isinstance(parent.left, ast.Tuple | ast.List)
            )
        )
        if sized:
            found.append(node.lineno)
    return found


def test_the_check_finds_a_bare_count_and_leaves_other_sevens():
    flagged = (
        "np.zeros(7)", "range(14)", "x.reshape(-1, 21)", "q.shape == (n, 7)", "q[:, :7]",
        "len(v) not in (1, 7)", "a.shape + (7,)", "(0.0,) * 7", "np.diag(p, 7)",
        "def f(n=7): pass", "require(a, 'q', (7,))", "rng.uniform(0, 1, size=(3, 14))",
    )  # fmt: skip
    for source in flagged:
        assert bare_counts(source) == [1], source
    for source in ("ax.legend(fontsize=7)", "CLASSES = 7", "v[..., 7]", "14 * v1", "range(8)"):
        assert bare_counts(source) == [], source


def test_no_bare_joint_count_in_the_package():
    bare = [
        f"{relative}:{line}"
        for path in sorted(PACKAGE.rglob("*.py"))
        if (relative := path.relative_to(PACKAGE).as_posix()) not in ALLOWED
        for line in bare_counts(path.read_text(encoding="utf-8"))
    ]
    assert bare == [], "bare joint counts (use N_JOINTS of marsecli.robot.arm):\n" + "\n".join(bare)
