"""Atomic file writes: a failed run never leaves a half-written result."""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

__all__ = ["write_text_atomic", "write_bytes_atomic", "write_folder_atomic",
           "check_replaceable_folder", "check_writable", "mark_folder", "writing",
           "RESULTS_MARKER"]

RESULTS_MARKER = ".mountopt-results"
"""File that :func:`write_folder_atomic` puts in every folder it writes. Only an empty folder or
one holding this marker is ever replaced, so that ``--out`` never deletes a user's own files."""

MARKER_TEXT = b"Written by mountopt: this folder is replaced whole by the next run that writes it.\n"
"""Content of :data:`RESULTS_MARKER`."""


_writes = [0]  # atomic writes in progress (a list: mutable without a global statement)


def writing() -> bool:
    """Whether an atomic write is in progress: a signal handler then lets it clean up first
    (``mountopt.cli.console``)."""
    return _writes[0] > 0


class _Writing:
    def __enter__(self):
        _writes[0] += 1

    def __exit__(self, *exc):
        _writes[0] -= 1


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
        with _Writing():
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


def check_replaceable_folder(folder) -> Path:
    """Raise unless ``folder`` is absent, an empty folder, or a folder mountopt wrote.

    Raises
    ------
    FileExistsError
        When ``folder`` is a file, or a non-empty folder without :data:`RESULTS_MARKER`.
    """
    import errno

    folder = Path(folder)
    if not folder.exists() and not folder.is_symlink():
        return folder
    if folder.is_symlink() or not folder.is_dir():
        raise FileExistsError(errno.EEXIST, "exists and is not a folder; choose another output",
                              str(folder))
    if any(folder.iterdir()) and not (folder / RESULTS_MARKER).is_file():
        raise FileExistsError(
            errno.EEXIST, f"is a folder mountopt did not write (no {RESULTS_MARKER}); it is "
            "never replaced: choose another output folder or empty it", str(folder))
    return folder


def mark_folder(folder) -> Path:
    """Put :data:`RESULTS_MARKER` in ``folder`` (created), for a command that writes files into
    it one by one (``mountopt analyze --coupling``) rather than replacing it whole."""
    return write_bytes_atomic(Path(folder) / RESULTS_MARKER, MARKER_TEXT)


def check_writable(path, folder: bool = False) -> Path:
    """Raise now, before any long computation, if ``path`` could not be written later.

    The nearest existing ancestor must be a folder in which a file can be created (tried, with
    a temporary file that is removed: permission bits alone do not tell, e.g. for root or on a
    read-only file system); ``path`` itself must not be a folder (for a file) or a file (for a
    ``folder``).

    Parameters
    ----------
    path : str or Path
        The file (or, with ``folder=True``, the folder) to be written.
    folder : bool
        Whether ``path`` is a folder.

    Raises
    ------
    OSError
        Its ``filename`` is ``path``.
    """
    import errno

    path = Path(path)
    if folder and path.exists() and not path.is_dir():
        raise FileExistsError(errno.EEXIST, "exists and is not a folder; choose another output",
                              str(path))
    if not folder and path.is_dir():
        raise IsADirectoryError(errno.EISDIR, os.strerror(errno.EISDIR), str(path))
    ancestor = path if folder and path.is_dir() else path.parent
    while not ancestor.exists() and ancestor != ancestor.parent:
        ancestor = ancestor.parent
    try:
        if not ancestor.is_dir():
            raise NotADirectoryError(errno.ENOTDIR, os.strerror(errno.ENOTDIR), str(ancestor))
        handle, probe = tempfile.mkstemp(prefix=".mountopt-probe.", dir=ancestor)
        os.close(handle)
        os.unlink(probe)
    except OSError as exc:
        raise OSError(exc.errno, f"cannot be written ({exc.strerror} in {ancestor})",
                      str(path)) from None
    return path


def write_folder_atomic(folder, files: dict) -> Path:
    """Replace ``folder`` whole by the given files: build it beside, then swap it in.

    A failed run leaves the previous folder as it was; a reader never sees a half-written one.
    Only a folder that :func:`check_replaceable_folder` accepts is replaced; the new one holds
    :data:`RESULTS_MARKER`.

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
    folder = check_replaceable_folder(folder)
    with _Writing():
        return _swap_in(folder, {**files, RESULTS_MARKER: MARKER_TEXT})


def _swap_in(folder: Path, files: dict) -> Path:
    import shutil

    parent = folder.parent
    try:
        parent.mkdir(parents=True, exist_ok=True)
        staging = Path(tempfile.mkdtemp(prefix=f".{folder.name}.", dir=parent))
    except OSError as exc:
        raise OSError(exc.errno, exc.strerror, str(folder)) from exc
    old = None
    try:
        umask = os.umask(0)
        os.umask(umask)
        staging.chmod(0o777 & ~umask)  # mkdtemp makes it 0700; results are for everyone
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
    except BaseException as exc:  # also KeyboardInterrupt and SystemExit (SIGTERM): no debris
        if old is not None and not folder.exists():
            os.replace(old / "previous", folder)
        shutil.rmtree(staging, ignore_errors=True)
        if isinstance(exc, OSError):
            raise OSError(exc.errno, exc.strerror, str(folder)) from exc
        raise
    finally:
        if old is not None:
            shutil.rmtree(old, ignore_errors=True)
    return folder
