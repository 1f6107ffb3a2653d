"""What the page "Identify your own runs" shows: the ``bikeid`` command's output and its records.

Each helper runs or reads the command (:mod:`bikeid_core.cli`) and returns something to
display; those that need run 105 are decorated with
:func:`bikeid_core.report.missing.needs_data`, so without the data they hand the
:class:`~bikeid_core.report.missing.Unavailable` stand-in through.

Examples
--------
>>> import tempfile
>>> out = command("--version", cwd=tempfile.mkdtemp())
>>> out.status, out.text.startswith("bikeid ")
(0, True)
"""
from __future__ import annotations

import contextlib
import html
import io
import json
from dataclasses import dataclass
from pathlib import Path

import pandas as pd

from bikeid_core import cli
from bikeid_core.files import copy_file
from bikeid_core.models.rider import GAIN_NAMES
from bikeid_core.report.missing import needs_data
from bikeid_core.thesis import printed

__all__ = ["CommandOutput", "command", "copy_run", "output_file", "read_record", "figure", "gains_option",
           "table_4_1_comparison", "recovery_table", "batch_table"]


@dataclass(frozen=True)
class CommandOutput:
    """What a ``bikeid`` command printed, its exit status and where it ran.

    Attributes
    ----------
    args : tuple of str
        The arguments after ``bikeid``.
    text : str
        stdout followed by stderr.
    status : int
        Exit status.
    cwd : Path
        Folder the command ran in (relative paths are relative to it).
    """

    args: tuple
    text: str
    status: int
    cwd: Path

    def option(self, name: str, default: str | None = None) -> str | None:
        """Value given to option ``name`` (e.g. ``"--out"``), or ``default``.

        Parameters
        ----------
        name : str
            Option as written on the command line, e.g. ``"--out"``.
        default : str, optional
            Returned when the option was not given.
        """
        args = list(self.args)
        return args[args.index(name) + 1] if name in args else default

    def file(self, name) -> Path:
        """A file in the folder the command ran in: ``cwd / name``.

        Parameters
        ----------
        name : str or Path
            Relative to :attr:`cwd`, e.g. the file a ``bikeid simulate`` wrote (:func:`output_file`).
        """
        return self.cwd / name

    def _repr_html_(self):
        return (f"<pre><b>$ bikeid {html.escape(' '.join(self.args))}</b>\n{html.escape(self.text)}"
                f"<i>(exit status {self.status})</i></pre>")

    def __repr__(self):
        return f"$ bikeid {' '.join(self.args)}\n{self.text}(exit status {self.status})"


@needs_data
def command(*args, cwd) -> CommandOutput:
    """Run ``bikeid ARGS`` (:func:`bikeid_core.cli.main`) in folder ``cwd``, capturing its output.

    Parameters
    ----------
    *args : str, Path or number
        Command-line arguments (converted with ``str``).
    cwd : str or Path
        Working folder (relative paths are relative to it).

    Returns
    -------
    CommandOutput
    """
    args = tuple(str(a) for a in args)
    out, err = io.StringIO(), io.StringIO()
    with contextlib.chdir(cwd), contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            status = cli.main(list(args))
        except SystemExit as exc:  # --help, usage errors
            status = int(exc.code or 0)
    return CommandOutput(args, out.getvalue() + err.getvalue(), status, Path(cwd))


#: ``files.copy_file``: a run file copied under a new name (``n_bytes=``: a truncated, unreadable copy).
copy_run = needs_data(copy_file)
#: ``cli.format_gains``: gains by name as the ``--gains`` argument of ``bikeid simulate``.
gains_option = needs_data(cli.format_gains)


@needs_data
def output_file(output: CommandOutput) -> Path:
    """The file a ``bikeid simulate`` wrote (its ``-o``), as a path relative to its folder.

    Parameters
    ----------
    output : CommandOutput
        A ``bikeid simulate`` command's output.
    """
    return Path(output.option("-o") or output.option("--output"))


@needs_data
def read_record(output: CommandOutput) -> dict:
    """The JSON record written by a ``bikeid identify`` command.

    Parameters
    ----------
    output : CommandOutput
        A ``bikeid identify`` command's output (its run file and ``--out`` folder).
    """
    return json.loads(_identify_output(output, ".json").read_text())


@needs_data
def figure(output: CommandOutput):
    """The PNG written by a ``bikeid identify`` command, for display (``IPython.display.Image``).

    Parameters
    ----------
    output : CommandOutput
        A ``bikeid identify`` command's output (its run file and ``--out`` folder).
    """
    from IPython.display import Image

    return Image(filename=str(_identify_output(output, ".png")))


@needs_data
def table_4_1_comparison(record: dict, run_id: int = 105) -> pd.DataFrame:
    """Identified gains of a record next to the thesis's selected model (Table 4-1, tau_d = 0).

    Parameters
    ----------
    record : dict
        JSON record of ``bikeid identify`` (:func:`read_record`).
    run_id : int, optional
        Run whose Table 4-1 selected model is compared.

    Returns
    -------
    pandas.DataFrame
        Index: the free gains; columns ``identified``, ``ci95`` (the record's recommended
        interval, ``"[low, high]"``), ``se bootstrap``, ``se Jacobian``, ``Table 4-1`` and
        ``difference (%)``.
    """
    row, _ = printed.selected_row(run_id)
    rows = {n: {"identified": record["gains"][n], "ci95": _interval(record["ci95"][n]),
                "se bootstrap": record["stderr_bootstrap"][n],
                "se Jacobian": record["stderr_jacobian"][n], "Table 4-1": row[n],
                "difference (%)": 100.0 * (record["gains"][n] / row[n] - 1.0) if row[n] else float("nan")}
            for n in record["free"]}
    return pd.DataFrame.from_dict(rows, orient="index")


@needs_data
def recovery_table(record: dict) -> pd.DataFrame:
    """Identified against true gains of a synthetic run's record.

    Parameters
    ----------
    record : dict
        JSON record of ``bikeid identify`` of a synthetic run (its metadata holds ``true_gains``).

    Returns
    -------
    pandas.DataFrame
        Index: the nonzero true gains and the free gains; columns ``true``, ``identified``
        (0 when not in the model), ``error (%)``, ``se bootstrap`` and ``error / se``.
    """
    true = record["metadata"]["true_gains"]
    names = [n for n in GAIN_NAMES if true.get(n, 0.0) != 0.0 or n in record["free"]]
    rows = {}
    for n in names:
        got = record["all_gains"][n]
        se = record["stderr_bootstrap"].get(n)
        rows[n] = {"true": true.get(n, 0.0), "identified": got,
                   "error (%)": 100.0 * (got / true[n] - 1.0) if true.get(n) else float("nan"),
                   "se bootstrap": se, "error / se": (got - true.get(n, 0.0)) / se if se else float("nan")}
    return pd.DataFrame.from_dict(rows, orient="index")


@needs_data
def batch_table(output: CommandOutput) -> pd.DataFrame:
    """The ``gains.csv`` of a ``bikeid batch`` command: the columns a reader looks at, one column per file.

    Parameters
    ----------
    output : CommandOutput
        A ``bikeid batch`` command's output (its ``--out`` folder holds ``gains.csv``).

    Returns
    -------
    pandas.DataFrame
        Rows: status, quality verdict, run id, speed, the nonzero gains, VAF, error; columns: file names.
    """
    t = pd.read_csv(output.cwd / output.option("--out", ".") / "gains.csv")
    t.index = t["file"].map(lambda f: Path(f).name)
    gains = [n for n in GAIN_NAMES if (t[n].fillna(0) != 0).any()]
    return t[["status", "quality", "run_id", "speed", *gains, "vaf", "error"]].round(3).T


# --------------------------------------------------------------------------- private


def _interval(pair) -> str:
    lo, hi = pair
    return "n/a" if lo is None or hi is None else f"[{lo:.4g}, {hi:.4g}]"


def _identify_output(output: CommandOutput, suffix: str) -> Path:
    run = Path(output.args[1])
    return output.cwd / output.option("--out", ".") / (run.stem + suffix)
