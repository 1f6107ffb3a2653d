"""Writing files so that nothing is ever lost or half-written.

Every file the package or the ``bikeid`` command writes goes through :func:`atomic_path`: the
content is written to a temporary file in the destination folder, flushed to disk, and renamed
into place with :func:`os.replace` (atomic on POSIX and Windows). A reader sees the old file or the
new one, never a truncated one; a process killed mid-write leaves the old file intact (and at most a
stray ``.<name>.*.tmp`` file, removed on the next error-free write path). An existing file is only
replaced when ``overwrite=True``.

Examples
--------
>>> import tempfile, pathlib
>>> d = pathlib.Path(tempfile.mkdtemp())
>>> p = write_text(d / "a.txt", "hello")
>>> p.read_text()
'hello'
>>> write_text(d / "a.txt", "again")
Traceback (most recent call last):
...
FileExistsError: ... exists; pass overwrite=True to replace it
"""
from __future__ import annotations

import contextlib
import os
import tempfile
from pathlib import Path

__all__ = ["atomic_path", "write_text", "write_bytes"]


@contextlib.contextmanager
def atomic_path(path, overwrite: bool = False, suffix: str | None = None):
    """Context manager yielding a temporary path that is renamed to ``path`` on success.

    Parameters
    ----------
    path : str or Path
        Destination. Its folder must exist.
    overwrite : bool
        Replace an existing file. False: raise :class:`FileExistsError` before writing anything.
    suffix : str, optional
        Suffix of the temporary file (default: that of ``path``, so libraries that choose the
        format from the extension, e.g. ``matplotlib.savefig``, still work).

    Yields
    ------
    Path
        Write the whole content to this path; on an exception it is deleted and ``path`` is
        left untouched.

    Raises
    ------
    FileExistsError
        ``path`` exists and ``overwrite`` is False.
    NotADirectoryError, FileNotFoundError
        The destination folder is not a folder or does not exist.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> d = pathlib.Path(tempfile.mkdtemp())
    >>> with atomic_path(d / "x.bin") as tmp:
    ...     _ = tmp.write_bytes(b"1234")
    >>> (d / "x.bin").read_bytes()
    b'1234'
    """
    path = Path(path)
    folder = path.parent
    if folder.exists() and not folder.is_dir():
        raise NotADirectoryError(f"cannot write {path}: {folder} is not a folder")
    if not folder.is_dir():
        raise FileNotFoundError(f"cannot write {path}: folder {folder} does not exist")
    if path.is_dir():
        raise IsADirectoryError(f"cannot write {path}: it is a folder")
    if path.exists() and not overwrite:
        raise FileExistsError(f"{path} exists; pass overwrite=True to replace it")
    fd, tmp = tempfile.mkstemp(dir=folder, prefix=f".{path.name}.", suffix=(path.suffix if suffix is None else suffix) + ".tmp")
    os.close(fd)
    tmp = Path(tmp)
    # mkstemp creates the file readable by its owner only; give it the permissions a plain
    # open() would (0666 minus the umask), or those of the file it replaces
    mode = path.stat().st_mode & 0o777 if path.exists() else 0o666 & ~_umask()
    os.chmod(tmp, mode)
    try:
        yield tmp
        with open(tmp, "rb") as fh:  # flush the data to disk before the rename
            os.fsync(fh.fileno())
        if path.exists() and not overwrite:  # appeared while we were writing
            raise FileExistsError(f"{path} appeared while writing; pass overwrite=True to replace it")
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            tmp.unlink()
        raise


def _umask() -> int:
    """The process's file-creation mask.

    Read from ``/proc/self/status`` where the system has it (setting the mask to read it back
    would race with threads creating files); elsewhere by setting and restoring it.
    """
    try:
        for line in Path("/proc/self/status").read_text().splitlines():
            if line.startswith("Umask:"):
                return int(line.split()[1], 8)
    except OSError:
        pass
    mask = os.umask(0o077)
    os.umask(mask)
    return mask


def write_text(path, text: str, overwrite: bool = False, encoding: str = "utf-8") -> Path:
    """Write ``text`` to ``path`` atomically (see :func:`atomic_path`); return the path.

    >>> import tempfile, pathlib
    >>> write_text(pathlib.Path(tempfile.mkdtemp()) / "r.json", "{}").name
    'r.json'
    """
    path = Path(path)
    with atomic_path(path, overwrite=overwrite) as tmp:
        tmp.write_text(text, encoding=encoding)
    return path


def write_bytes(path, data: bytes, overwrite: bool = False) -> Path:
    """Write ``data`` to ``path`` atomically (see :func:`atomic_path`); return the path.

    >>> import tempfile, pathlib
    >>> write_bytes(pathlib.Path(tempfile.mkdtemp()) / "b.bin", b"x").stat().st_size
    1
    """
    path = Path(path)
    with atomic_path(path, overwrite=overwrite) as tmp:
        tmp.write_bytes(data)
    return path
