"""control/ and sim/ read no file: the stages read the records (io/) and pass objects down, so
neither layer imports io's readers, the recording readers of ingest/, nor the readers of
task-space target files and swivel models (issue 34, Build 2)."""

from tests.test_layers import _imports, _modules

#: What reads a file: io's artifact, contract and input readers, the recordings' readers, the
#: task-space target files' and the swivel models' readers.
READERS = (
    "marsecli.io.artifacts",
    "marsecli.io.contracts",
    "marsecli.io.inputs",
    "marsecli.ingest",
    "marsecli.targets",
    "marsecli.swivel.store",
)


def test_control_and_sim_import_no_reader():
    found = [
        f"{module} imports {imported}"
        for module, path in _modules().items()
        if module.startswith(("marsecli.control", "marsecli.sim"))
        for imported in sorted(_imports(module, path))
        if imported.startswith(READERS)
    ]
    assert found == []
