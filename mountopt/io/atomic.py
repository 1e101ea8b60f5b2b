"""Atomic file writes: a failed run never leaves a half-written result."""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

__all__ = ["write_text_atomic", "write_bytes_atomic", "write_folder_atomic"]


def write_bytes_atomic(path, data: bytes) -> Path:
    """Write ``data`` to ``path`` through a temporary file in the same folder and a rename.

    Parameters
    ----------
    path : str or Path
        Destination; its parent folders are created.

    Returns
    -------
    Path
        The destination.

    Raises
    ------
    OSError
        If the file cannot be written. Its ``filename`` is the destination (not the temporary
        file), which is left untouched; no temporary file remains.
    """
    path = Path(path)
    try:
        _write_and_rename(path, data)
    except OSError as exc:
        raise OSError(exc.errno, exc.strerror, str(path)) from exc
    return path


def _write_and_rename(path: Path, data: bytes) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    handle, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(handle, "wb") as stream:
            stream.write(data)
            stream.flush()
            os.fsync(stream.fileno())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def write_text_atomic(path, text: str) -> Path:
    """Write UTF-8 ``text`` atomically (see :func:`write_bytes_atomic`)."""
    return write_bytes_atomic(path, text.encode("utf-8"))


def write_folder_atomic(folder, files: dict) -> Path:
    """Replace ``folder`` whole by the given files: build it beside, then swap it in.

    A failed run leaves the previous folder as it was; a reader never sees a half-written one.

    Parameters
    ----------
    folder : str or Path
        Destination folder.
    files : dict
        Relative file name → bytes.

    Returns
    -------
    Path
        ``folder``.
    """
    import shutil

    folder = Path(folder)
    parent = folder.parent
    try:
        parent.mkdir(parents=True, exist_ok=True)
        staging = Path(tempfile.mkdtemp(prefix=f".{folder.name}.", dir=parent))
        umask = os.umask(0)
        os.umask(umask)
        staging.chmod(0o777 & ~umask)  # mkdtemp makes it 0700; results are for everyone
    except OSError as exc:
        raise OSError(exc.errno, exc.strerror, str(folder)) from exc
    old = None
    try:
        for name, data in files.items():
            target = staging / name
            target.parent.mkdir(parents=True, exist_ok=True)
            with open(target, "wb") as stream:
                stream.write(data)
                stream.flush()
                os.fsync(stream.fileno())
        if folder.exists():
            old = Path(tempfile.mkdtemp(prefix=f".{folder.name}.old.", dir=parent))
            os.replace(folder, old / "previous")
        os.replace(staging, folder)
    except OSError as exc:
        if old is not None and not folder.exists():
            os.replace(old / "previous", folder)
        shutil.rmtree(staging, ignore_errors=True)
        raise OSError(exc.errno, exc.strerror, str(folder)) from exc
    finally:
        if old is not None:
            shutil.rmtree(old, ignore_errors=True)
    return folder
