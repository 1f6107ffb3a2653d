"""The registry of measured runs: which files exist, where they are looked up, their checksums.

The thesis (de Lange 2011, chapter 3) analysed four lateral-perturbation runs of the UC Davis
instrumented bicycle, exported by BicycleDataProcessor as MATLAB ``.mat`` files and published on
figshare (DOI 10.6084/m9.figshare.659465, CC-BY 3.0, Moore, Hubbard et al.).

* :data:`REGISTRY` lists the runs (run id, file name, sha256 where known, whether the file ships
  with the repository); ``data/registry.csv`` holds the same table, with the thesis's Table 3-2
  columns, for readers. What the thesis prints about each run is in
  :data:`bikeid_core.thesis.printed.TABLE_3_2`.
* :func:`run_path` is the one place that says where a run is looked up: the folder
  ``BIKEID_DATA_DIR`` when that is set; otherwise ``data/`` for run 105 (it ships with the
  repository) and ``data/cache/`` for the others (``make data`` downloads them there).

Examples
--------
>>> registry_entry(105).filename
'00105.mat'
>>> run_path(280, "/some/folder").as_posix()
'/some/folder/00280.mat'
"""
from __future__ import annotations

import hashlib
from dataclasses import dataclass
from pathlib import Path

from bikeid_core import config, validate

__all__ = [
    "RunInfo",
    "REGISTRY",
    "RESTORE_SHIPPED",
    "FIGSHARE_DOI",
    "FIGSHARE_LANDING",
    "registry_entry",
    "run_path",
    "available_runs",
    "sha256",
    "missing_message",
]

FIGSHARE_DOI = "10.6084/m9.figshare.659465"
FIGSHARE_LANDING = f"https://doi.org/{FIGSHARE_DOI}"


@dataclass(frozen=True)
class RunInfo:
    """One row of the run registry.

    Attributes
    ----------
    run_id : int
        UC Davis run number.
    filename : str
        File name of the BicycleDataProcessor export.
    sha256 : str or None
        SHA-256 of the file, where known.
    shipped : bool
        The file ships with the package (:func:`bikeid_core.config.shipped_data_dir`).
    """

    run_id: int
    filename: str
    sha256: str | None = None
    shipped: bool = False


#: The four runs of thesis Table 3-2. Only the checksum of 00105.mat is known (the copy that
#: ships with the package); the others are verified once someone records them.
#: How to restore a damaged or missing run that ships with the package (105).
RESTORE_SHIPPED = ("in a repository checkout: git checkout -- data/00105.mat "
                   "(data/00105.mat links to it); an installed package: pip install --force-reinstall bikeid")

REGISTRY: tuple[RunInfo, ...] = (
    RunInfo(105, "00105.mat", "5c8ec39659e72fe96297a16a00289db08b40d2fe4be3f1a45c759764815c205f",
            shipped=True),
    RunInfo(280, "00280.mat"),
    RunInfo(282, "00282.mat"),
    RunInfo(285, "00285.mat"),
)


def registry_entry(run_id: int) -> RunInfo:
    """Return the :data:`REGISTRY` row of ``run_id``.

    Parameters
    ----------
    run_id : int
        UC Davis run number.

    Returns
    -------
    RunInfo

    Raises
    ------
    TypeError
        If ``run_id`` is not an integer (e.g. ``"abc"`` or ``105.9``).
    ValueError
        If the run is not in the registry.

    >>> registry_entry(105).shipped
    True
    >>> registry_entry("abc")
    Traceback (most recent call last):
    ...
    TypeError: run_id must be an integer, got str 'abc'
    """
    rid = validate.integer("run_id", run_id)
    for info in REGISTRY:
        if info.run_id == rid:
            return info
    known = ", ".join(str(i.run_id) for i in REGISTRY)
    raise ValueError(f"run_id {rid} is not in the registry (known runs: {known}); load the "
                     "file with bikeid_core.data.loader.load_file(path), or add the run to "
                     "bikeid_core.data.registry.REGISTRY and data/registry.csv")


def run_path(run_id: int, data_dir: str | Path | None = None) -> Path:
    """Path where run ``run_id`` is looked up (it need not exist).

    Parameters
    ----------
    run_id : int
        UC Davis run number.
    data_dir : str or Path, optional
        Folder. Default: ``BIKEID_DATA_DIR`` when set; otherwise ``<repo>/data`` for a run that
        ships with the package (105, :func:`bikeid_core.config.shipped_data_dir`) and
        :func:`bikeid_core.config.data_dir` for the others.

    Returns
    -------
    pathlib.Path

    >>> run_path(105, "/tmp").name
    '00105.mat'
    """
    info = registry_entry(run_id)
    if data_dir is not None:
        folder = Path(data_dir)
    elif config.data_dir_setting() is not None:
        folder = config.data_dir_setting()
    elif info.shipped:
        folder = config.run105_dir()
    else:
        folder = config.data_dir()
    return folder / info.filename


def available_runs(data_dir: str | Path | None = None) -> list[int]:
    """Run ids of the registry whose file is present (see :func:`run_path`).

    Only existence is checked here; :func:`bikeid_core.data.loader.load_run` validates the
    contents.

    Parameters
    ----------
    data_dir : str or Path, optional
        Folder; default as in :func:`run_path`.

    Returns
    -------
    list of int

    >>> available_runs("/nonexistent-folder")
    []
    """
    return [i.run_id for i in REGISTRY if run_path(i.run_id, data_dir).is_file()]


def sha256(path: str | Path) -> str:
    """Hex SHA-256 digest of a file.

    Parameters
    ----------
    path : str or Path
        File to hash.

    Returns
    -------
    str
        64 hexadecimal characters.

    >>> import tempfile, os
    >>> with tempfile.NamedTemporaryFile(delete=False) as f:
    ...     _ = f.write(b"abc")
    >>> sha256(f.name)[:12]
    'ba7816bf8f01'
    >>> os.unlink(f.name)
    """
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for chunk in iter(lambda: fh.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


def missing_message(path: Path, info: RunInfo | None = None) -> str:
    """What to say when a run file is not where it is looked for.

    Parameters
    ----------
    path : pathlib.Path
        Where the file was looked for.
    info : RunInfo, optional
        Its registry row.

    Returns
    -------
    str

    >>> "BIKEID_DATA_DIR" in missing_message(Path("/x/00280.mat"))
    True
    """
    what = f"run {info.run_id} ({info.filename})" if info else str(Path(path).name)
    hint = (f" Run 105 ships with the package: restore it ({RESTORE_SHIPPED}), or unset BIKEID_DATA_DIR."
            if info is not None and info.shipped else "")
    return (f"{what} not found: looked for {path}. Set BIKEID_DATA_DIR to the folder "
            f"that holds the BicycleDataProcessor .mat exports, or run `make data` "
            f"(python -m bikeid_core.data.fetch) to download them from figshare "
            f"({FIGSHARE_LANDING}, CC-BY 3.0); see data/README.md.{hint}")
