"""The documents in docs/ cover what the code has: every artifact contract, every command, and
every docs/ file the code cites exists."""

import re
from pathlib import Path

import typer

import marsecli
from marsecli.cli import app
from marsecli.io.contracts import CONTRACTS

ROOT = Path(marsecli.__file__).parent.parent
DOCS = ROOT / "docs"


def _commands(group, prefix: str = "marse") -> list[str]:
    """Every leaf command of a typer group, as ``marse <group> <command>``."""
    names = []
    for name, command in group.commands.items():
        if hasattr(command, "commands"):
            names += _commands(command, f"{prefix} {name}")
        else:
            names.append(f"{prefix} {name}")
    return names


def test_every_contract_has_a_section_in_artifacts_md():
    headings = re.findall(r"^## `([^`]+)`", (DOCS / "artifacts.md").read_text(), re.M)
    assert sorted(headings) == sorted(c.schema for c in CONTRACTS)


def test_every_command_is_described_in_commands_md():
    text = (DOCS / "commands.md").read_text()
    described = set(re.findall(r"^\*\*`(marse [a-z -]+?)(?: [A-Z\[-].*)?`\*\*", text, re.M))
    commands = _commands(typer.main.get_command(app))
    assert "marse ingest kinect" in commands
    assert sorted(set(commands) - described) == []
    assert sorted(described - set(commands)) == []


def test_every_docs_file_the_code_cites_exists():
    cited = {
        name
        for path in (ROOT / "marsecli").rglob("*.py")
        for name in re.findall(r"docs/([a-z_-]+\.md)", path.read_text(encoding="utf-8"))
    }
    assert cited, "the code cites its documents"
    assert sorted(name for name in cited if not (DOCS / name).is_file()) == []


def test_the_readme_lists_every_document_and_their_links_resolve():
    readme = (ROOT / "README.md").read_text()
    for doc in sorted(DOCS.glob("*.md")):
        assert f"docs/{doc.name}" in readme, doc.name
        for link in re.findall(r"\]\(([^)#]+)\)", doc.read_text()):
            if "://" not in link:
                assert (doc.parent / link).resolve().exists(), f"{doc.name}: {link}"
