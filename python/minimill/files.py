"""Output files and folders written whole or not at all.

Every file goes to a temporary name in the target directory first and is
renamed into place only once it is complete, and a run folder (``--out``) is
written as a temporary folder beside the target and renamed into place, so an
interrupted run (Ctrl-C, a crash, a full disk) never leaves a half-written
report behind.
"""

from __future__ import annotations

import contextlib
import os
import shutil
import tempfile
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import IO


@contextlib.contextmanager
def atomic_path(target: str | os.PathLike[str], suffix: str = "") -> Iterator[Path]:
    """Yield a temporary path beside ``target``; rename it to ``target`` on success.

    On an exception (KeyboardInterrupt included) the temporary file is removed
    and ``target`` is left as it was.
    """
    target = Path(target)
    target.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=f".part{suffix}", dir=target.parent)
    os.close(fd)
    tmp_path = Path(tmp)
    try:
        yield tmp_path
        # mkstemp makes the file private (0600); give it the permissions of any new file.
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp_path, 0o666 & ~umask)
        os.replace(tmp_path, target)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            tmp_path.unlink()
        raise


def write_text(target: str | os.PathLike[str], text: str) -> Path:
    """Write a text file atomically."""
    with atomic_path(target) as tmp:
        tmp.write_text(text, encoding="utf-8")
    return Path(target)


def write_with(target: str | os.PathLike[str], writer: Callable[[IO[bytes]], None],
               suffix: str = "") -> Path:
    """Write a binary file atomically with ``writer(file_object)``."""
    with atomic_path(target, suffix) as tmp, open(tmp, "wb") as f:
        writer(f)
    return Path(target)


#: What a run folder holds (``--out``): only such entries may be replaced by a new run.
RUN_FOLDER_FILES = ("*.json", "*.npz", "*.png", "*.html", "*.csv", "*.yaml")


class OutDirError(ValueError):
    """An output folder that cannot be written (it exists and holds something else)."""


def check_replaceable(target: str | os.PathLike[str]) -> None:
    """Raise :class:`OutDirError` unless ``target`` is absent, empty, or a run folder.

    A run folder holds only regular files of :data:`RUN_FOLDER_FILES`; anything
    else (a sub-folder, a source file) means ``target`` is not one, and writing the
    run there would delete it.
    """
    target = Path(target)
    if not target.exists():
        return
    if not target.is_dir():
        raise OutDirError("exists and is not a folder")
    for p in target.iterdir():
        if not (p.is_file() and not p.is_symlink() and any(p.match(g) for g in RUN_FOLDER_FILES)):
            raise OutDirError(f"exists and holds {p.name!r}, which a run folder does not: "
                              "choose an empty or new folder (an existing run folder is replaced)")


@contextlib.contextmanager
def atomic_dir(target: str | os.PathLike[str]) -> Iterator[Path]:
    """Yield a temporary folder beside ``target``; on success it becomes ``target``.

    An existing ``target`` (a run folder, see :func:`check_replaceable`) is
    replaced as a whole: it is renamed aside, the new folder renamed into
    place, then the old one deleted, so ``target`` holds either the old run or
    the new one, never a mix. On an exception (Ctrl-C included) the temporary
    folder is deleted and ``target`` is left as it was.
    """
    target = Path(target)
    check_replaceable(target)
    target.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{target.name}.", suffix=".part", dir=target.parent))
    try:
        yield tmp
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o777 & ~umask)
        old = None
        if target.exists():
            old = Path(tempfile.mkdtemp(prefix=f".{target.name}.", suffix=".old", dir=target.parent))
            os.replace(target, old / target.name)
        os.replace(tmp, target)
        if old is not None:
            shutil.rmtree(old, ignore_errors=True)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
