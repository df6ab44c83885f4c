"""A folder output's manifest (docs/files.md): the names and content hashes of every file marse
wrote into it, written last. A folder is marse's own, and may be replaced, only when it is
empty or its manifest lists exactly what it holds: the same files, with the same content, and
no other file, folder or link."""

import hashlib
import json
import os
from pathlib import Path

from marsecli.io.jsontext import loads

__all__ = ["MANIFEST", "file_identity", "file_sha256", "foreign_entry", "write_manifest"]

#: The file marking a folder as marse's own output (JSON: what wrote it, and its files' hashes).
MANIFEST = ".marse-manifest.json"
_WRITER = "marse"


def file_sha256(path: Path) -> str:
    """SHA-256 hex digest of a file's bytes."""
    digest = hashlib.sha256()
    with open(path, "rb") as handle:
        for chunk in iter(lambda: handle.read(1 << 20), b""):
            digest.update(chunk)
    return digest.hexdigest()


def _entries(folder: Path) -> tuple[dict[str, Path], list[str]]:
    """The regular files under ``folder`` (by relative name, the manifest left out), and every
    other entry: folders, links and special files (relative names)."""
    files, others = {}, []
    for root, dirs, names in os.walk(folder):
        base = Path(root)
        for name in dirs:
            others.append(str((base / name).relative_to(folder)) + "/")
        for name in names:
            path = base / name
            relative = str(path.relative_to(folder))
            if relative == MANIFEST:
                continue
            if path.is_file() and not path.is_symlink():
                files[relative] = path
            else:
                others.append(relative)
    return files, others


def write_manifest(folder: Path) -> list[str]:
    """Write ``folder``'s manifest (every file in it, with its hash); returns the names."""
    files, _ = _entries(folder)
    listed = {name: file_sha256(path) for name, path in sorted(files.items())}
    (folder / MANIFEST).write_text(json.dumps({"written_by": _WRITER, "files": listed}))
    return list(listed)


def _listed(folder: Path) -> dict[str, str] | None:
    """The files and hashes ``folder``'s manifest lists; None when it has no manifest of
    marse's (missing, not JSON, or not of its form)."""
    manifest = folder / MANIFEST
    if manifest.is_symlink() or not manifest.is_file():
        return None
    try:
        value = loads(manifest.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    if not isinstance(value, dict) or value.get("written_by") != _WRITER:
        return None
    files = value.get("files")
    if not isinstance(files, dict) or not all(
        isinstance(k, str) and isinstance(v, str) for k, v in files.items()
    ):
        return None
    return files


def foreign_entry(folder: Path) -> str | None:
    """Why the existing ``folder`` is not marse's own to replace (naming the first entry marse
    did not write, or its manifest), or None when it is empty or exactly its manifest."""
    if not any(folder.iterdir()):
        return None
    listed = _listed(folder)
    if listed is None:
        return f"it has no {MANIFEST} of marse's"
    files, others = _entries(folder)
    needed = {str(parent) + "/" for name in listed for parent in Path(name).parents}
    for name in sorted(others):
        if name not in needed:
            return f"it holds {name}, which its {MANIFEST} does not list"
    for name, path in sorted(files.items()):
        if name not in listed:
            return f"it holds {name}, which its {MANIFEST} does not list"
        if file_sha256(path) != listed[name]:
            return f"its {name} changed since marse wrote it"
    missing = sorted(set(listed) - set(files))
    if missing:
        return f"its {MANIFEST} lists {missing[0]}, which is not there"
    return None


def file_identity(path: Path | None) -> tuple | None:
    """A file as a cache's key: its path, size and modification time (cheap beside its
    :func:`file_sha256`; a file changed since is another key). None for no file."""
    if path is None:
        return None
    stat = Path(path).stat()
    return str(path), stat.st_size, stat.st_mtime_ns
