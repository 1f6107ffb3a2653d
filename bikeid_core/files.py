"""Writing files so that nothing is ever lost or half-written.

Every file the package or the ``bikeid`` command writes goes through :func:`atomic_path`: the
content is written to a temporary file in the destination folder, flushed to disk, and renamed
into place with :func:`os.replace` (atomic on POSIX and Windows). A reader sees the old file or the
new one, never a truncated one; a process killed mid-write leaves the old file intact and at most a
stray temporary file ``.<name>.<pid>.<random><suffix>.tmp``. The next successful write of the same
file removes such strays of writers that are no longer running (their process id, in the name, is
not alive on this machine) and strays without a process id older than :data:`STALE_SECONDS`; the
temporary file of a writer that is still running is never touched. An existing file is only
replaced when ``overwrite=True`` (refused with :class:`OverwriteRefused`, a
:class:`FileExistsError`, whose ``path`` the command line reports with its own word, ``--force``).

:func:`check_targets` and :func:`check_folder` say before a long computation whether its outputs
can be written (a dangling symbolic link, a file where a folder is expected, a read-only folder,
an existing output): the command checks them first, so a refusal costs nothing.

Examples
--------
>>> import tempfile, pathlib
>>> d = pathlib.Path(tempfile.mkdtemp())
>>> p = write_text(d / "a.txt", "hello")
>>> p.read_text()
'hello'
>>> write_text(d / "a.txt", "again")  # doctest: +ELLIPSIS
Traceback (most recent call last):
...
bikeid_core.files.OverwriteRefused: .../a.txt exists; pass overwrite=True to replace it
"""
from __future__ import annotations

import contextlib
import os
import tempfile
import time
from pathlib import Path

__all__ = ["STALE_SECONDS", "OverwriteRefused", "atomic_path", "write_text", "write_bytes", "copy_file",
           "check_folder", "check_targets", "remove_stale_temporaries"]

#: Age (s) after which a stray temporary file without a process id in its name is removed.
STALE_SECONDS = 3600.0


class OverwriteRefused(FileExistsError):
    """An existing file that is replaced only when asked (``overwrite=True``, ``--force``).

    Parameters
    ----------
    path : str or Path
        The file.
    detail : str, optional
        The end of the message (default ``"exists"``).

    Examples
    --------
    >>> e = OverwriteRefused("gains.csv")
    >>> str(e), e.path.name
    ('gains.csv exists; pass overwrite=True to replace it', 'gains.csv')
    """

    def __init__(self, path, detail: str = "exists"):
        self.path = Path(path)
        self.detail = detail
        super().__init__(f"{path} {detail}; pass overwrite=True to replace it")

    def __reduce__(self):
        return (type(self), (self.path, self.detail))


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
    OverwriteRefused
        ``path`` exists (or is a symbolic link) and ``overwrite`` is False (a
        :class:`FileExistsError`).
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
    if (path.exists() or path.is_symlink()) and not overwrite:
        raise OverwriteRefused(path, "exists" if path.exists() else
                               f"is a symbolic link (to {os.readlink(path)}, which does not exist)")
    fd, tmp = tempfile.mkstemp(dir=folder, prefix=f".{path.name}.{os.getpid()}.",
                               suffix=(path.suffix if suffix is None else suffix) + ".tmp")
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
            raise OverwriteRefused(path, "appeared while writing")
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            tmp.unlink()
        raise
    remove_stale_temporaries(path)


def remove_stale_temporaries(path) -> list:
    """Remove the temporary files that killed writers of ``path`` left behind.

    Parameters
    ----------
    path : str or Path
        A file written by :func:`atomic_path`.

    Returns
    -------
    list of Path
        The files removed: ``.<name>.<pid>.*.tmp`` whose process is not running, and
        ``.<name>.*.tmp`` without a process id that are older than :data:`STALE_SECONDS`.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> d = pathlib.Path(tempfile.mkdtemp())
    >>> _ = (d / ".r.json.999999999.ab12.json.tmp").write_text("half")   # no such process
    >>> [p.name for p in remove_stale_temporaries(d / "r.json")]
    ['.r.json.999999999.ab12.json.tmp']
    """
    path = Path(path)
    removed = []
    prefix = f".{path.name}."
    try:
        candidates = [p for p in path.parent.iterdir() if p.name.startswith(prefix) and p.name.endswith(".tmp")]
    except OSError:
        return removed
    for p in candidates:
        pid_text = p.name[len(prefix):].split(".", 1)[0]
        try:
            if pid_text.isdigit():
                if _alive(int(pid_text)):
                    continue
            elif time.time() - p.lstat().st_mtime < STALE_SECONDS:
                continue
            if p.is_file() and not p.is_symlink():
                p.unlink()
                removed.append(p)
        except OSError:  # vanished, or not ours to remove: leave it
            continue
    return removed


def _alive(pid: int) -> bool:
    if pid == os.getpid():
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except (PermissionError, OverflowError, ValueError):  # someone else's process / no such pid
        return pid <= 2**22 and not isinstance(pid, bool)
    return True


def check_folder(folder, create: bool = True) -> Path:
    """Check, before computing, that files can be written into ``folder``.

    Parameters
    ----------
    folder : str or Path
        The output folder (``--out``).
    create : bool, optional
        The folder may be missing (it is created when the outputs are written); then its nearest
        existing parent must be a writable folder.

    Returns
    -------
    Path

    Raises
    ------
    FileNotFoundError
        ``folder`` (or a parent) is a dangling symbolic link, or is missing and ``create`` is False.
    NotADirectoryError
        ``folder`` or a parent is a file.
    PermissionError
        The folder (or the parent it would be created in) cannot be written (read-only folder or
        file system); found by creating and removing a probe file.

    Examples
    --------
    >>> import tempfile, pathlib, os
    >>> d = pathlib.Path(tempfile.mkdtemp())
    >>> os.symlink(d / "gone", d / "out")
    >>> check_folder(d / "out")  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    FileNotFoundError: output folder .../out is a symbolic link to .../gone, which does not exist
    """
    folder = Path(folder)
    probe = folder
    while True:
        if probe.is_symlink() and not probe.exists():
            raise FileNotFoundError(f"output folder {folder}"
                                    + ("" if probe == folder else f": {probe}")
                                    + f" is a symbolic link to {os.readlink(probe)}, which does not exist")
        if probe.exists():
            break
        if not create:
            raise FileNotFoundError(f"output folder {folder} does not exist")
        if probe.parent == probe:
            break
        probe = probe.parent
    if not probe.is_dir():
        raise NotADirectoryError(f"output folder {folder}"
                                 + ("" if probe == folder else f": {probe}")
                                 + " is not a folder (it is a file)")
    try:
        fd, name = tempfile.mkstemp(dir=probe, prefix=".bikeid-write-probe.", suffix=".tmp")
        os.close(fd)
        os.unlink(name)
    except OSError as exc:
        where = "" if probe == folder else f" (it would be created in {probe})"
        raise PermissionError(f"output folder {folder}{where} cannot be written: "
                              f"{exc.strerror or exc}") from None
    return folder


def check_targets(paths, overwrite: bool = False) -> None:
    """Check, before computing, that every output file can be written.

    Parameters
    ----------
    paths : iterable of str or Path
        The files that will be written.
    overwrite : bool, optional
        Existing files may be replaced.

    Raises
    ------
    OverwriteRefused
        A file exists (or is a symbolic link) and ``overwrite`` is False.
    IsADirectoryError
        A target is a folder.
    FileNotFoundError, NotADirectoryError, PermissionError
        See :func:`check_folder` (the folder may still be missing).

    Examples
    --------
    >>> import tempfile, pathlib
    >>> d = pathlib.Path(tempfile.mkdtemp())
    >>> check_targets([d / "new" / "a.json"])
    >>> _ = write_text(d / "b.json", "{}")
    >>> check_targets([d / "b.json"])  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    bikeid_core.files.OverwriteRefused: .../b.json exists; pass overwrite=True to replace it
    """
    paths = [Path(p) for p in paths]
    for folder in dict.fromkeys(p.parent for p in paths):
        check_folder(folder)
    for p in paths:
        if p.is_dir():
            raise IsADirectoryError(f"cannot write {p}: it is a folder")
        if (p.exists() or p.is_symlink()) and not overwrite:
            raise OverwriteRefused(p, "exists" if p.exists() else
                                   f"is a symbolic link (to {os.readlink(p)}, which does not exist)")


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

    Parameters
    ----------
    path : str or pathlib.Path
        File to write.
    text : str
        Content.
    overwrite : bool, optional
        Replace an existing file (otherwise an existing ``path`` is an error).
    encoding : str, optional
        Text encoding.

    Examples
    --------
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

    Parameters
    ----------
    path : str or pathlib.Path
        File to write.
    data : bytes
        Content.
    overwrite : bool, optional
        Replace an existing file (otherwise an existing ``path`` is an error).

    Examples
    --------
    >>> import tempfile, pathlib
    >>> write_bytes(pathlib.Path(tempfile.mkdtemp()) / "b.bin", b"x").stat().st_size
    1
    """
    path = Path(path)
    with atomic_path(path, overwrite=overwrite) as tmp:
        tmp.write_bytes(data)
    return path


def copy_file(src, dest, overwrite: bool = False, n_bytes: int | None = None) -> Path:
    """Copy ``src`` to ``dest`` atomically (:func:`write_bytes`); return ``dest``.

    Parameters
    ----------
    src : str or pathlib.Path
        File to copy.
    dest : str or pathlib.Path
        New file.
    overwrite : bool, optional
        Replace an existing ``dest`` (otherwise an existing ``dest`` is an error).
    n_bytes : int, optional
        Copy only the first ``n_bytes`` bytes: a truncated file, e.g. a damaged run for a
        demonstration or a test (default: the whole file).

    Examples
    --------
    >>> import tempfile, pathlib
    >>> d = pathlib.Path(tempfile.mkdtemp())
    >>> copy_file(write_bytes(d / "a.bin", b"abcdef"), d / "b.bin", n_bytes=2).read_bytes()
    b'ab'
    """
    data = Path(src).read_bytes()
    return write_bytes(dest, data if n_bytes is None else data[:n_bytes], overwrite=overwrite)
