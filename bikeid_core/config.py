"""Locations of data and results.

One setting each, never paths relative to a notebook:

* measured runs: when the environment variable ``BIKEID_DATA_DIR`` is set, it is *the* folder
  in which every run is looked up (and where ``make data`` puts downloads); when it is not set,
  run 105, which ships with the repository, is read from ``<repo>/data``
  (:func:`shipped_data_dir`) and every other run from the gitignored ``<repo>/data/cache``
  (:func:`data_dir`);
* each chapter writes its headline numbers to :func:`results_dir`, which is
  ``BIKEID_RESULTS_DIR`` when set and ``<repo>/results`` otherwise;
* ``BIKEID_REQUIRE_DATA=1`` turns a missing measured run into an error
  (:func:`require_data`).

A setting that names a file where a folder is expected is an error that names the setting.
"""
from __future__ import annotations

import os
from pathlib import Path

__all__ = ["repo_root", "data_dir", "data_dir_setting", "shipped_data_dir", "results_dir",
           "require_data"]


def repo_root() -> Path:
    """Return the repository root (the folder holding ``pyproject.toml``).

    The package is installed in editable mode, so the root is the parent of
    the package folder.

    >>> (repo_root() / "bikeid_core").is_dir()
    True
    """
    return Path(__file__).resolve().parents[1]


def _folder_setting(var: str) -> Path | None:
    env = os.environ.get(var, "").strip()
    if not env:
        return None
    path = Path(env).expanduser().resolve()
    if path.exists() and not path.is_dir():
        raise NotADirectoryError(
            f"{var}={env!r} names a file, not a folder: point {var} at a folder "
            f"(or unset it to use the default)")
    return path


def data_dir_setting() -> Path | None:
    """The folder named by ``BIKEID_DATA_DIR``, or ``None`` when it is not set.

    Returns
    -------
    pathlib.Path or None

    Raises
    ------
    NotADirectoryError
        If ``BIKEID_DATA_DIR`` names an existing file.

    >>> data_dir_setting() is None or data_dir_setting().is_absolute()
    True
    """
    return _folder_setting("BIKEID_DATA_DIR")


def data_dir() -> Path:
    """Return the folder for downloaded runs (and every run, when ``BIKEID_DATA_DIR`` is set).

    ``BIKEID_DATA_DIR`` if set, else ``<repo>/data/cache`` (gitignored). Run 105 ships in
    :func:`shipped_data_dir`; :func:`bikeid_core.data.registry.run_path` says where one run is
    looked up.

    >>> isinstance(data_dir(), Path)
    True
    """
    env = data_dir_setting()
    return env if env is not None else repo_root() / "data" / "cache"


def shipped_data_dir() -> Path:
    """Return ``<repo>/data``, the folder of the run that ships with the repository (105).

    >>> shipped_data_dir().name
    'data'
    """
    return repo_root() / "data"


def results_dir(create: bool = True) -> Path:
    """Return (and, for writing, create) the folder for ``results/<chapter>.json``.

    Parameters
    ----------
    create : bool, optional
        Create the folder when it is missing (writers); readers pass False, so a mistyped
        ``BIKEID_RESULTS_DIR`` is not created by reading.

    Raises
    ------
    NotADirectoryError
        If ``BIKEID_RESULTS_DIR`` names a file.

    >>> results_dir().is_dir()
    True
    """
    env = _folder_setting("BIKEID_RESULTS_DIR")
    path = env if env is not None else repo_root() / "results"
    if create:
        path.mkdir(parents=True, exist_ok=True)
    return path


def require_data() -> bool:
    """True when ``BIKEID_REQUIRE_DATA`` is set to a true value (``1``, ``true``, ``yes``).

    >>> isinstance(require_data(), bool)
    True
    """
    return os.environ.get("BIKEID_REQUIRE_DATA", "").strip().lower() in {"1", "true", "yes"}
