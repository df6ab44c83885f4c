"""The MPC solver as a package with a face (docs/architecture.md): its public types in
``marsecli.control.mpc``, its compiled kernels taking bundles rather than long argument lists,
and no reference solver among its modules."""

import ast
from pathlib import Path

import marsecli.control.mpc as mpc

PACKAGE = Path(mpc.__file__).parent
#: The most positional arguments a compiled kernel of the package takes.
MOST_ARGUMENTS = 10


def _kernels() -> dict[str, int]:
    """Every Numba-compiled function of the package, by module and name: its arguments."""
    found = {}
    for path in sorted(PACKAGE.glob("*.py")):
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.FunctionDef) and any(
                "njit" in ast.unparse(decorator) for decorator in node.decorator_list
            ):
                found[f"{path.stem}.{node.name}"] = len(node.args.args)
    return found


def test_the_face_is_the_solver_its_problem_and_its_results():
    assert hasattr(mpc, "__path__")  # a package, its stages in modules of their own
    assert sorted(mpc.__all__) == ["CondensedQp", "MpcProblem", "MpcSolution", "TubeMpc"]
    assert all(getattr(mpc, name).__module__.startswith(mpc.__name__) for name in mpc.__all__)


def test_compiled_kernels_take_bundles_not_long_argument_lists():
    kernels = _kernels()
    assert len(kernels) > 30  # the whole solve is here
    long = {name: n for name, n in kernels.items() if n > MOST_ARGUMENTS}
    assert long == {}, f"kernels over {MOST_ARGUMENTS} arguments: {long}"


def test_no_reference_solver_in_the_production_package():
    """The CVXPY reference (and the bench's peers) live beside the bench, not in the solver."""
    for path in PACKAGE.glob("*.py"):
        imported = set()
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.Import):
                imported.update(alias.name.split(".")[0] for alias in node.names)
            elif isinstance(node, ast.ImportFrom):
                imported.add((node.module or "").split(".")[0])
        assert not imported & {"cvxpy", "clarabel", "daqp"}, path.name
    assert not (PACKAGE.parent / "mpc_reference.py").exists()
