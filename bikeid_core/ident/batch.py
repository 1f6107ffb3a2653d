"""Identify many runs: one row of gains per file, failures recorded, any executor.

:func:`identify_many` runs :func:`bikeid_core.ident.pipeline.identify` on each item (a
``.mat`` path or a loaded run) and returns one table row per item, in the order given.
A run that fails (not a run, no pulses, NaNs, too slow...) gets ``status = "failed"`` and
its error message; the others go on. The work is spread over any
:class:`concurrent.futures.Executor`: none (in this process), a process pool (``jobs``), or
a dask.distributed cluster through ``Client.get_executor()`` -- the same call.

:func:`expand_items` turns folders into their ``.mat`` files (sorted) for ``bikeid batch``.

Examples
--------
>>> table = identify_many(["/nonexistent/run.mat"], progress=False)
>>> table.loc[0, "status"], table.loc[0, "error"].startswith("FileNotFoundError")
('failed', True)
"""
from __future__ import annotations

import concurrent.futures as cf
import contextlib
import functools
import multiprocessing
import os
import signal
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pandas as pd

from bikeid_core import validate
from bikeid_core.data.table import TABLE_SUFFIXES
from bikeid_core.ident import pipeline, quality
from bikeid_core.models.rider import GAIN_NAMES

__all__ = ["COLUMNS", "expand_items", "identify_one", "identify_many", "map_tasks", "one_line"]

#: Columns of the table, in order: the item, the run, the gains (``GAIN_NAMES``; 0 for a gain the
#: selected model fixes), their bootstrap standard errors ``se_<gain>`` and Jacobian standard errors
#: ``se_jac_<gain>`` (empty for fixed gains), the fit quality, the quality verdict (``"ok"`` or the
#: flag codes of :mod:`bikeid_core.ident.quality`, ``;``-separated) and the outcome.
COLUMNS = (("file", "run_id", "rider", "speed", "method") + GAIN_NAMES
           + tuple(f"se_{n}" for n in GAIN_NAMES) + tuple(f"se_jac_{n}" for n in GAIN_NAMES)
           + ("free", "vaf", "vaf_measured", "stable", "max_pole_real", "quality", "model", "delay", "n_boot",
              "time_s", "status", "error"))


def expand_items(items) -> list[Path]:
    """Files to identify: each folder replaced by its runs (sorted), files kept.

    A folder's runs are its ``*.mat`` files and its ``.csv``/``.parquet`` tables that have a
    description beside them (same stem, ``.toml``; other tables, e.g. a previous
    ``gains.csv``, are not runs).

    Parameters
    ----------
    items : iterable of str or Path
        Files and folders.

    Returns
    -------
    list of Path
        In the order given; a folder's files sorted by name.

    Raises
    ------
    ValueError
        No item, or a folder holding no ``.mat`` file.
    FileNotFoundError
        An item that does not exist.

    Examples
    --------
    >>> import tempfile
    >>> expand_items([tempfile.mkdtemp()])
    Traceback (most recent call last):
    ...
    ValueError: folder ... holds no .mat file and no table with a .toml description (no runs to identify)
    """
    items = validate.nonempty("items", items)
    out = []
    for item in items:
        p = Path(item)
        if p.is_dir():
            found = sorted(q for q in p.iterdir() if q.is_file() and (
                q.suffix.lower() == ".mat"
                or (q.suffix.lower() in TABLE_SUFFIXES and q.with_suffix(".toml").is_file())))
            if not found:
                raise ValueError(f"folder {p} holds no .mat file and no table with a .toml "
                                 "description (no runs to identify)")
            out.extend(found)
        elif p.exists():
            out.append(p)
        else:
            raise FileNotFoundError(f"{p} does not exist")
    return out


def identify_one(item, identify_kw=None) -> dict:
    """One table row for one item; never raises (a failure is a row with its error).

    Parameters
    ----------
    item : str, Path or Run
        A ``.mat`` export or a loaded run.
    identify_kw : dict, optional
        Keyword arguments of :func:`bikeid_core.ident.pipeline.identify`.

    Returns
    -------
    dict
        Keys :data:`COLUMNS`.

    Examples
    --------
    >>> identify_one("/nonexistent/run.mat")["status"]
    'failed'
    """
    kw = dict(identify_kw or {})
    kw["keep_traces"] = False
    row = dict.fromkeys(COLUMNS)
    row["file"] = str(item) if isinstance(item, (str, Path)) else f"<run {getattr(item, 'run_id', '?')}>"
    row.update(method=kw.get("method", pipeline.DEFAULT_METHOD), model=_label(kw.get("model", "reduced")),
               delay=kw.get("delay", "none"), n_boot=kw.get("n_boot"))
    t = time.perf_counter()
    try:
        res = pipeline.identify(item, **kw)
    except Exception as exc:  # a batch records every failure and goes on
        row.update(status="failed", error=one_line(exc), time_s=time.perf_counter() - t)
        return row
    row.update(run_id=res.run_id, rider=res.rider, speed=res.speed, free=",".join(res.free),
               n_boot=res.settings["n_boot"],
               vaf=res.vaf, vaf_measured=res.vaf_measured, stable=res.stable,
               max_pole_real=float(np.max(res.poles.real)), quality=quality.summary(res.quality),
               status="ok", error="",
               time_s=time.perf_counter() - t)
    row.update(res.all_gains)
    for n in GAIN_NAMES:
        row[f"se_{n}"] = res.stderr_bootstrap.get(n)
        row[f"se_jac_{n}"] = res.stderr_jacobian.get(n)
    return row


def identify_many(items, *, executor: cf.Executor | None = None, jobs: int = 1, progress: bool = True,
                  **identify_kw) -> pd.DataFrame:
    """Identify each item; one row per item, failures recorded (never raised).

    Parameters
    ----------
    items : iterable of str, Path or Run
        ``.mat`` exports (see :func:`expand_items` for folders) or loaded runs.
    executor : concurrent.futures.Executor, optional
        Where to run the items, e.g. ``dask.distributed.Client(...).get_executor()``.
        Default: in this process when ``jobs == 1``, else a process pool of ``jobs``
        workers (spawned; shut down at the end).
    jobs : int, optional
        Number of worker processes when no executor is given.
    progress : bool, optional
        Show a progress bar (tqdm, on stderr).
    **identify_kw
        Passed to :func:`bikeid_core.ident.pipeline.identify` (``model``, ``delay``,
        ``seed``, ``n_boot``, ...).

    Returns
    -------
    pandas.DataFrame
        Columns :data:`COLUMNS`, one row per item in the order of ``items``; ``status`` is
        ``"ok"`` or ``"failed"`` (then ``error`` holds the one-line message).

    Examples
    --------
    >>> from concurrent.futures import ThreadPoolExecutor
    >>> with ThreadPoolExecutor(2) as ex:
    ...     t = identify_many(["/no/a.mat", "/no/b.mat"], executor=ex, progress=False)
    >>> t["status"].tolist()
    ['failed', 'failed']
    """
    items = list(items)

    def failed_row(i, exc):   # the worker itself died (e.g. killed): record it
        row = dict.fromkeys(COLUMNS)
        row.update(file=str(items[i]), status="failed", error=one_line(exc))
        return row

    rows = map_tasks(functools.partial(identify_one, identify_kw=identify_kw), items, executor=executor,
                     jobs=jobs, progress=progress, desc="bikeid batch", unit="run", on_error=failed_row)
    table = pd.DataFrame(rows, columns=list(COLUMNS))
    table["run_id"] = table["run_id"].astype("Int64")   # an integer column with gaps for failures
    return table


def map_tasks(fn, tasks, *, executor: cf.Executor | None = None, jobs: int = 1, progress: bool = True,
              desc: str = "bikeid", unit: str = "task", on_error=None) -> list:
    """``[fn(t) for t in tasks]`` on any executor, in the order given, with a progress bar.

    The one parallel path of the package: :func:`identify_many` and the method study
    (``design.validation``) both run through it.

    Parameters
    ----------
    fn : callable
        One argument; picklable (a module-level function or a ``functools.partial`` of one)
        when the work leaves this process.
    tasks : iterable
        Arguments of ``fn``.
    executor : concurrent.futures.Executor, optional
        Where to run, e.g. ``dask.distributed.Client(...).get_executor()``. Default: in this
        process when ``jobs == 1``, else a process pool of ``jobs`` workers (spawned; shut
        down at the end; they end with this process even when it is killed, and leave Ctrl-C
        to it: :func:`_worker_start`; an exception here, Ctrl-C included, stops them at once).
    jobs : int, optional
        Number of worker processes when no executor is given.
    progress : bool, optional
        Show a progress bar (tqdm, on stderr).
    desc, unit : str, optional
        Label and unit of the progress bar.
    on_error : callable, optional
        ``on_error(i, exc)`` gives the result of task ``i`` when its future raised (the worker
        died); default: re-raise.

    Returns
    -------
    list
        One result per task, in the order of ``tasks``.

    Examples
    --------
    >>> from concurrent.futures import ThreadPoolExecutor
    >>> with ThreadPoolExecutor(2) as ex:
    ...     map_tasks(abs, [-1, 2, -3], executor=ex, progress=False)
    [1, 2, 3]
    """
    from tqdm import tqdm   # plain text bar (stderr), also inside a notebook

    tasks = list(tasks)
    jobs = validate.integer("jobs", jobs, lo=1)
    bar = tqdm(total=len(tasks), disable=not progress, unit=unit, desc=desc)
    out: list = [None] * len(tasks)
    own = None
    try:
        if executor is None and jobs == 1:
            for i, task in enumerate(tasks):
                out[i] = fn(task)
                bar.update()
        else:
            if executor is None:
                own = executor = cf.ProcessPoolExecutor(max_workers=jobs,
                                                        mp_context=multiprocessing.get_context("spawn"),
                                                        initializer=_worker_start, initargs=(os.getpid(),))
            with _sigint_ignored(own is not None):   # the workers start while it is ignored
                futures = {executor.submit(fn, task): i for i, task in enumerate(tasks)}
            for fut in cf.as_completed(futures):
                i = futures[fut]
                try:
                    out[i] = fut.result()
                except Exception as exc:
                    if on_error is None:
                        raise
                    out[i] = on_error(i, exc)
                bar.update()
    except BaseException:   # a failed task, Ctrl-C, SIGTERM: stop the workers now, not after their tasks
        if own is not None:
            _stop_workers(own)
            own = None
        raise
    finally:
        bar.close()
        if own is not None:
            own.shutdown()
    return out


#: ``prctl`` option (linux/prctl.h): the signal a process gets when its parent dies.
_PR_SET_PDEATHSIG = 1


def _worker_start(parent_pid: int) -> None:
    """Initializer of :func:`map_tasks`' worker processes: end with the parent, leave Ctrl-C to it.

    Ctrl-C in a terminal reaches every process of the group: the workers ignore it and the parent
    stops them (no traceback from each worker). A parent killed outright (SIGKILL, an
    out-of-memory kill) cannot stop them: on Linux the kernel kills each worker when its parent
    dies (``prctl(PR_SET_PDEATHSIG)``); elsewhere, and as a second guard, a thread of the worker
    ends it within half a second of the parent's death (its parent process id changes).

    Parameters
    ----------
    parent_pid : int
        Process id of the process that started the pool.
    """
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    if sys.platform.startswith("linux"):
        try:
            import ctypes

            ctypes.CDLL(None, use_errno=True).prctl(_PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0)
        except (OSError, AttributeError):   # no libc prctl: the watching thread remains
            pass
    if os.getppid() != parent_pid:   # the parent died before this worker started
        os._exit(1)

    def watch():
        while os.getppid() == parent_pid:
            time.sleep(0.5)
        os._exit(1)

    threading.Thread(target=watch, name="bikeid-parent-watch", daemon=True).start()


@contextlib.contextmanager
def _sigint_ignored(active: bool = True):
    """Ignore SIGINT while worker processes are started: a process inherits the ignored signal
    (and Python then installs no KeyboardInterrupt handler), so a Ctrl-C that comes while a worker
    is still importing prints no traceback from it; the parent handles Ctrl-C."""
    if not active or threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)


def _stop_workers(pool: cf.ProcessPoolExecutor) -> None:
    """Terminate a process pool's workers and cancel what is queued, without waiting."""
    terminate = getattr(pool, "terminate_workers", None)   # Python >= 3.14
    if terminate is not None:
        terminate()
        return
    for proc in list((getattr(pool, "_processes", None) or {}).values()):
        proc.terminate()
    pool.shutdown(wait=False, cancel_futures=True)


def one_line(exc: BaseException) -> str:
    """``"<ExceptionType>: <message>"`` on one line (whitespace runs collapsed).

    Parameters
    ----------
    exc : BaseException
        The exception to describe.

    Examples
    --------
    >>> one_line(ValueError("bad\\n  file"))
    'ValueError: bad file'
    """
    return f"{type(exc).__name__}: {' '.join(str(exc).split())}"


def _label(model) -> str:
    return model if isinstance(model, str) else ",".join(model)
