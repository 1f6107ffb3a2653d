"""Shared, cached inputs of several errata checks (computed once per process)."""
from __future__ import annotations

import functools
from bikeid_core.data.loader import load_run
from bikeid_core.design import signals
from bikeid_core.ident.problem import problem_from_run

@functools.lru_cache(maxsize=1)
def _multisine():
    """The book's multisine (``signals.design_multisine()`` with its defaults), computed once."""

    return signals.design_multisine()


@functools.lru_cache(maxsize=1)
def _problem105():
    """``ident.problem.problem_from_run(105)`` (FIR target of run 105), computed once."""

    _run(105)  # a missing run raises FileNotFoundError here
    return problem_from_run(105)


def _run(run_id: int):
    """Load a measured run (raises FileNotFoundError when missing)."""

    return load_run(run_id)
