"""Atomic file writes: write a temporary file beside the target, flush it to disk, rename.

A reader (or a crash) never sees a half-written file: the target is either the old file or the
new one.
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path


def atomic_write_bytes(path: str | Path, data: bytes) -> Path:
    """Write ``data`` to ``path`` atomically (creating parent folders); returns the path."""
    target = Path(path)
    target.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp", dir=target.parent)
    try:
        with os.fdopen(fd, "wb") as handle:
            handle.write(data)
            handle.flush()
            os.fsync(handle.fileno())
        os.chmod(tmp, 0o644)  # mkstemp makes 0600; results are meant to be shared
        os.replace(tmp, target)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return target


def atomic_write_text(path: str | Path, text: str) -> Path:
    """Write ``text`` (UTF-8) to ``path`` atomically; returns the path."""
    return atomic_write_bytes(path, text.encode("utf-8"))


def check_writable_file(path: str | Path, field: str, folder_field: str | None = None) -> None:
    """``ValueError`` (one line naming ``field``) unless the file ``path`` can be written: not
    an existing folder, in a folder that can be written or made (:func:`check_writable_folder`,
    its line naming ``folder_field`` where that option gave the folder; default ``field``)."""
    if Path(path).is_dir():
        raise ValueError(f"{field}: {path} is a folder; give {field} a file name")
    check_writable_folder(Path(path).absolute().parent, folder_field or field)


def check_writable_folder(path: str | Path, field: str) -> None:
    """``ValueError`` (one line naming ``field``) unless files can be written in the folder
    ``path`` or it can be made: a scratch folder is made and removed in its nearest existing
    ancestor (a link counts as existing, dangling or not), so nothing is left behind either
    way (a file in the way, no permission, a read-only or special file system)."""
    folder = existing = Path(path).absolute()
    try:
        while not (existing.is_symlink() or existing.exists()):
            existing = existing.parent
        if not existing.is_dir():
            raise NotADirectoryError(20, "Not a directory")
        os.rmdir(tempfile.mkdtemp(prefix=".navbench-check-", dir=existing))
    except OSError as error:
        where = "" if existing == folder else f" at {existing}"
        raise ValueError(
            f"{field}: cannot write in {path} ({error.strerror or error}{where}); give a "
            "folder this user can write"
        ) from None
