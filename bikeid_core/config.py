"""Locations of data and results.

One setting each, never paths relative to a notebook:

* measured runs are looked up in :func:`data_dir`, which is the environment
  variable ``BIKEID_DATA_DIR`` when set and ``<repo>/data/cache`` otherwise;
* each chapter writes its headline numbers to :func:`results_dir`, which is
  ``BIKEID_RESULTS_DIR`` when set and ``<repo>/results`` otherwise.
* ``BIKEID_REQUIRE_DATA=1`` turns a missing measured run into an error
  (:func:`require_data`).
"""
from __future__ import annotations

import os
from pathlib import Path

__all__ = ["repo_root", "data_dir", "results_dir", "require_data"]


def repo_root() -> Path:
    """Return the repository root (the folder holding ``pyproject.toml``).

    The package is installed in editable mode, so the root is the parent of
    the package folder.

    >>> (repo_root() / "bikeid_core").is_dir()
    True
    """
    return Path(__file__).resolve().parents[1]


def data_dir() -> Path:
    """Return the folder in which measured runs are looked up.

    ``BIKEID_DATA_DIR`` if set, else ``<repo>/data/cache`` (gitignored).

    >>> isinstance(data_dir(), Path)
    True
    """
    env = os.environ.get("BIKEID_DATA_DIR")
    if env:
        return Path(env).expanduser().resolve()
    return repo_root() / "data" / "cache"


def results_dir() -> Path:
    """Return (and create) the folder for ``results/<chapter>.json``.

    >>> results_dir().is_dir()
    True
    """
    env = os.environ.get("BIKEID_RESULTS_DIR")
    path = Path(env).expanduser().resolve() if env else repo_root() / "results"
    path.mkdir(parents=True, exist_ok=True)
    return path


def require_data() -> bool:
    """True when ``BIKEID_REQUIRE_DATA`` is set to a true value (``1``, ``true``, ``yes``).

    >>> isinstance(require_data(), bool)
    True
    """
    return os.environ.get("BIKEID_REQUIRE_DATA", "").strip().lower() in {"1", "true", "yes"}
