"""Locations of data and results.

One setting each, never paths relative to a notebook:

* measured runs: when the environment variable ``BIKEID_DATA_DIR`` is set, it is *the* folder
  in which every run is looked up (and where ``make data`` puts downloads); when it is not set,
  run 105, which ships with the package (``bikeid_core/data/shipped/``, package data of the
  wheel; ``data/00105.mat`` in the repository, :func:`run105_dir`), is read from
  :func:`shipped_data_dir` and every other run from :func:`data_dir`: the gitignored
  ``<repo>/data/cache`` in a repository checkout, the user's cache folder
  (``$XDG_CACHE_HOME/bikeid``, default ``~/.cache/bikeid``) for an installed package;
* each chapter writes its headline numbers to :func:`results_dir`, which is
  ``BIKEID_RESULTS_DIR`` when set, ``<repo>/results`` in a repository checkout and
  ``./results`` (the current folder) for an installed package;
* ``BIKEID_REQUIRE_DATA=1`` turns a missing measured run into an error
  (:func:`require_data`).

A setting that names a file where a folder is expected is an error that names the setting.
"""
from __future__ import annotations

import os
from pathlib import Path

__all__ = ["repo_root", "in_repository", "data_dir", "data_dir_setting", "shipped_data_dir", "run105_dir",
           "results_dir", "require_data"]

_PACKAGE = Path(__file__).resolve().parent


def in_repository() -> bool:
    """True when this package is the ``bikeid_core`` folder of a repository checkout (an
    editable install, or the checkout on the path), False for an installed wheel.

    The test: the package's parent folder holds the repository's ``pyproject.toml``.

    >>> isinstance(in_repository(), bool)
    True
    """
    return (_PACKAGE.parent / "pyproject.toml").is_file()


def repo_root() -> Path:
    """Return the repository root (the folder holding ``pyproject.toml``).

    Raises
    ------
    RuntimeError
        When the package is installed from a wheel (its parent is ``site-packages``, not a
        repository): the repository's folders (``results/``, ``data/cache``, ``notebooks/``)
        do not exist there.

    >>> in_repository() is False or (repo_root() / "bikeid_core").is_dir()
    True
    """
    if not in_repository():
        raise RuntimeError(f"bikeid_core is installed ({_PACKAGE}), not in a repository checkout: "
                           "there is no repository root")
    return _PACKAGE.parent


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

    ``BIKEID_DATA_DIR`` if set, else ``<repo>/data/cache`` (gitignored) in a repository
    checkout and ``$XDG_CACHE_HOME/bikeid`` (default ``~/.cache/bikeid``) for an installed
    package. Run 105 ships in :func:`shipped_data_dir`;
    :func:`bikeid_core.data.registry.run_path` says where one run is looked up.

    >>> isinstance(data_dir(), Path)
    True
    """
    env = data_dir_setting()
    if env is not None:
        return env
    if in_repository():
        return repo_root() / "data" / "cache"
    cache = os.environ.get("XDG_CACHE_HOME", "").strip()
    return (Path(cache).expanduser() if cache else Path.home() / ".cache") / "bikeid"


def shipped_data_dir() -> Path:
    """Return the folder of the files that ship with the package: run 105 (``00105.mat``,
    CC-BY 3.0, its attribution in the folder's ``README.md``) and the published gains of
    Schwab et al. (2013).

    It is ``bikeid_core/data/shipped`` (package data of the wheel). Run 105 itself is in git
    once, as ``data/00105.mat``; ``make wheel`` copies it into this folder of the wheel, so
    :func:`run105_dir` says where it is.

    >>> shipped_data_dir().name
    'shipped'
    """
    return _PACKAGE / "data" / "shipped"


def run105_dir() -> Path:
    """Return the folder of run 105 (``00105.mat``): ``data/`` of the repository in a checkout,
    :func:`shipped_data_dir` in an installed wheel.

    >>> (run105_dir() / "00105.mat").is_file()
    True
    """
    return repo_root() / "data" if in_repository() else shipped_data_dir()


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
    path = env if env is not None else repo_root() / "results" if in_repository() else Path.cwd() / "results"
    if create:
        path.mkdir(parents=True, exist_ok=True)
    return path


def require_data() -> bool:
    """True when ``BIKEID_REQUIRE_DATA`` is set to a true value (``1``, ``true``, ``yes``).

    >>> isinstance(require_data(), bool)
    True
    """
    return os.environ.get("BIKEID_REQUIRE_DATA", "").strip().lower() in {"1", "true", "yes"}
