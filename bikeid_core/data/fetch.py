"""Download the published measurement archive and place the registry runs, losing nothing.

``python -m bikeid_core.data.fetch`` (``make data``) downloads the archive of the figshare
record (DOI 10.6084/m9.figshare.659465, CC-BY 3.0) with pooch, extracts it into a temporary
folder and places every registry run it contains where :func:`bikeid_core.data.registry.run_path`
looks for it. Nothing here runs during a book build or the tests.

Nothing is lost or silently replaced:

* a file is placed by copying it to a temporary file in the destination folder, verifying the
  copy's checksum and renaming it into place (:func:`bikeid_core.files.atomic_path`): an
  interrupted fetch leaves the previous file, never a half-written one;
* a downloaded run that fails its registry checksum is not placed (and ``fetch`` fails);
* a file already in place that is identical to the download (or verified by the registry) is
  left alone;
* a file in place whose checksum differs from the download (a user's edited run, another
  version) is **kept**, and the command says so and exits with status 1; ``--force`` replaces
  it.

Examples
--------
>>> main(["--status", "--dest", "/nonexistent-folder"])  # doctest: +ELLIPSIS
data folder: /nonexistent-folder
    105  00105.mat  missing
...
0
"""
from __future__ import annotations

import argparse
import os
import shutil
import sys
import tarfile
import tempfile
from pathlib import Path

from bikeid_core import config, files
from bikeid_core.data import registry

__all__ = ["ARCHIVE_URL", "fetch", "main"]

#: Archive URL printed in the README of the companion code (moorepants/RiderID, 2013).
#: It could not be tested from the development machine (no internet); override it with
#: the environment variable ``BIKEID_DATA_URL`` or ``--url``.
ARCHIVE_URL = "http://files.figshare.com/1017793/rider_id_measurements.tar.gz"

PLACED, IDENTICAL, KEPT, REPLACED, ABSENT = (
    "placed", "kept (identical to the download)", "kept: differs from the download; pass --force to replace it",
    "replaced (--force)", "not in the archive")


def fetch(data_dir: str | Path | None = None, url: str | None = None,
          known_hash: str | None = None, *, archive: str | Path | None = None,
          force: bool = False) -> dict[str, str]:
    """Download the published archive (or use a local copy) and place the registry runs.

    Parameters
    ----------
    data_dir : str or Path, optional
        Destination folder of every run; default
        :func:`bikeid_core.data.registry.run_path` of each run (``BIKEID_DATA_DIR`` when set,
        else ``data/`` for run 105 and ``data/cache/`` for the others).
    url : str, optional
        Archive URL; default environment variable ``BIKEID_DATA_URL``, else
        :data:`ARCHIVE_URL` (from the RiderID README; untested here).
    known_hash : str, optional
        ``"sha256:<hex>"`` of the archive, if known (default: environment variable
        ``BIKEID_DATA_SHA256``; unknown otherwise, so the archive itself is not
        verified, only the run files with a registry checksum).
    archive : str or Path, optional
        A ``.tar.gz`` archive already on disk (downloaded by hand): nothing is downloaded.
    force : bool, default False
        Replace a file in place whose checksum differs from the download.

    Returns
    -------
    dict of str to str
        For each registry file: what happened (``"placed"``, ``"kept (identical to the
        download)"``, ``"kept: differs from the download; pass --force to replace it"``,
        ``"replaced (--force)"`` or ``"not in the archive"``).

    Raises
    ------
    RuntimeError
        If the download fails or the archive cannot be read (the message says how to place
        the files by hand).
    ValueError
        If a downloaded run fails its registry checksum (the good ones are placed first; the
        bad one is not).

    Examples
    --------
    >>> fetch("data/cache")  # doctest: +SKIP
    {'00105.mat': 'kept (identical to the download)', '00280.mat': 'placed', ...}
    """
    url = url or os.environ.get("BIKEID_DATA_URL") or ARCHIVE_URL
    known_hash = known_hash or os.environ.get("BIKEID_DATA_SHA256") or None
    dest = Path(data_dir) if data_dir is not None else None
    cache = (dest if dest is not None else config.data_dir()) / "download"
    cache.mkdir(parents=True, exist_ok=True)
    source = Path(archive) if archive is not None else _download(url, known_hash, cache)
    status: dict[str, str] = {}
    rejected = []
    with tempfile.TemporaryDirectory(dir=cache, prefix=".extract-") as tmp:
        members = _extract(source, Path(tmp), url)
        for info in registry.REGISTRY:
            src = members.get(info.filename)
            if src is None:
                status[info.filename] = ABSENT
                continue
            new_sha = registry.sha256(src)
            if info.sha256 is not None and new_sha != info.sha256:
                rejected.append(f"{info.filename} in {source} has sha256 {new_sha}, the registry "
                                f"expects {info.sha256}")
                status[info.filename] = "rejected: fails its registry checksum"
                continue
            target = registry.run_path(info.run_id, dest)
            status[info.filename] = _place(src, target, new_sha, force)
    if rejected:
        raise ValueError("not placed, the download fails its registry checksum (a different "
                         "or damaged file; nothing in place was touched): " + "; ".join(rejected))
    return status


def main(argv=None) -> int:
    """Command line: ``python -m bikeid_core.data.fetch [--status] [--force] ...``.

    Parameters
    ----------
    argv : list of str, optional
        Arguments (default ``sys.argv[1:]``).

    Returns
    -------
    int
        Exit status: 0 when every file is in place, 1 on an error or when a differing file
        was kept (the message says to pass ``--force``).
    """
    parser = argparse.ArgumentParser(prog="python -m bikeid_core.data.fetch",
                                     description="Download the measured runs of the bikeid book.")
    parser.add_argument("--url", default=None, help="archive URL (BIKEID_DATA_URL)")
    parser.add_argument("--dest", default=None, help="folder (default: BIKEID_DATA_DIR, else "
                                                     "data/ for run 105 and data/cache/)")
    parser.add_argument("--sha256", default=None, help="'sha256:<hex>' of the archive")
    parser.add_argument("--archive", default=None, help="use this .tar.gz instead of downloading")
    parser.add_argument("--force", action="store_true",
                        help="replace files whose checksum differs from the download")
    parser.add_argument("--status", action="store_true",
                        help="only list the registry runs found, download nothing")
    args = parser.parse_args(argv)
    if args.status:
        found = set(registry.available_runs(args.dest))
        folder = args.dest or (config.data_dir_setting() or f"{config.run105_dir()} (run 105), "
                                                             f"{config.data_dir()} (others)")
        print(f"data folder: {folder}")
        for info in registry.REGISTRY:
            print(f"  {info.run_id:5d}  {info.filename}  "
                  f"{'found' if info.run_id in found else 'missing'}")
        return 0
    try:
        status = fetch(args.dest, url=args.url, known_hash=args.sha256, archive=args.archive,
                       force=args.force)
    except (RuntimeError, ValueError, OSError) as exc:
        print(exc, file=sys.stderr)
        return 1
    for name, what in status.items():
        print(f"  {name}: {what}", file=sys.stderr if what == KEPT else sys.stdout)
    return 1 if KEPT in status.values() else 0


# --------------------------------------------------------------------------- private


def _download(url: str, known_hash: str | None, folder: Path) -> Path:
    import pooch  # deferred on purpose: only `make data` needs it

    try:
        return Path(pooch.retrieve(url, known_hash=known_hash, path=folder, progressbar=False))
    except Exception as exc:  # network, HTTP or hash errors: say what to do
        raise RuntimeError(
            f"could not download {url}: {exc}\nDownload the measurement files by hand "
            f"from {registry.FIGSHARE_LANDING} and pass the archive with --archive, or put "
            f"{', '.join(i.filename for i in registry.REGISTRY)} in the data folder (or point "
            "BIKEID_DATA_DIR at the folder holding them); see data/README.md.") from exc


def _extract(source: Path, folder: Path, url: str) -> dict[str, Path]:
    """Extract ``source`` into ``folder``; return the extracted files by base name."""
    try:
        with tarfile.open(source) as tar:
            tar.extractall(folder, filter="data")
    except (tarfile.TarError, OSError) as exc:
        raise RuntimeError(
            f"{source} (from {url}) is not a readable .tar.gz archive: {exc}. Download it "
            f"again or by hand from {registry.FIGSHARE_LANDING} (see data/README.md).") from exc
    return {p.name: p for p in folder.rglob("*.mat") if p.is_file()}


def _place(src: Path, target: Path, new_sha: str, force: bool) -> str:
    """Copy ``src`` to ``target`` through a verified temporary file, never losing ``target``."""
    exists = target.is_file()
    if exists:
        if registry.sha256(target) == new_sha:
            return IDENTICAL
        if not force:
            return KEPT
    target.parent.mkdir(parents=True, exist_ok=True)
    with files.atomic_path(target, overwrite=exists) as tmp:
        shutil.copyfile(src, tmp)
        copied = registry.sha256(tmp)
        if copied != new_sha:
            raise OSError(f"copy of {src} to {tmp} is damaged (sha256 {copied}, expected "
                          f"{new_sha}); {target} was not touched")
    return REPLACED if exists else PLACED


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
