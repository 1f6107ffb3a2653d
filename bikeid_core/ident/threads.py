"""One BLAS thread for the fits (threadpoolctl).

The fits do many small matrix operations; on a shared 2-core machine BLAS worker
threads spinning between calls make them 5-20x slower. :func:`single_thread_blas`
limits every BLAS/OpenMP library loaded by numpy and scipy to one thread for the
enclosed code and restores the previous limits afterwards
(``threadpoolctl.ThreadpoolController.limit``); :func:`single_threaded` is the same as
a decorator.
"""
from __future__ import annotations

import functools

import scipy.linalg  # noqa: F401  (load scipy's BLAS before the controller looks for libraries)
from threadpoolctl import ThreadpoolController

__all__ = ["single_thread_blas", "single_threaded"]

_CONTROLLER = None


def single_thread_blas():
    """Context manager: BLAS limited to one thread inside, restored after.

    Examples
    --------
    >>> import numpy as np
    >>> with single_thread_blas():
    ...     _ = np.ones((3, 3)) @ np.ones(3)
    """
    global _CONTROLLER
    if _CONTROLLER is None:
        _CONTROLLER = ThreadpoolController()
    return _CONTROLLER.limit(limits=1)


def single_threaded(func):
    """Decorator running ``func`` inside :func:`single_thread_blas`.

    Parameters
    ----------
    func : callable
        Function to wrap.

    Examples
    --------
    >>> @single_threaded
    ... def f():
    ...     return 1
    >>> f()
    1
    """
    @functools.wraps(func)
    def wrapper(*args, **kwargs):
        with single_thread_blas():
            return func(*args, **kwargs)
    return wrapper
