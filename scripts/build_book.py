"""Build the HTML book with Jupyter Book 1.x, strictly (-W --keep-going).

One configuration (``book/_config.yml``) and one toc (``book/_toc.yml``) for every mode:

``execute`` (``make book``)
    Sources are the MyST notebooks in ``notebooks/``; every notebook is executed
    (``execute_notebooks: force``) and a failing cell fails the build.
``render`` (``make test``)
    Sources are the copies in ``_nb/`` that nbmake has just executed (``--overwrite``);
    they are rendered without executing again. ``_nb/book`` links to ``book/`` so that
    the document names, and hence every cross-reference, are the same in both modes.
``nodata-execute`` (``make test``, alongside nbmake)
    The book as a reader without the measured runs sees it, part 1: the pages that need
    measured data (:func:`data_pages`) are executed with ``BIKEID_DATA_DIR`` pointing at an
    empty folder and ``BIKEID_RESULTS_DIR`` at a scratch folder (``results/`` is not touched),
    into ``_nb/nodata/notebooks``. The other pages do not depend on the data.
``nodata`` (``make test``, after ``render``)
    Part 2: the ``render`` build (``book/_build``) is copied to ``_nb/nodata/build`` and
    rebuilt incrementally with the data pages swapped for their no-data executions, so
    only those pages are read and written again. HTML in ``_nb/nodata/build/html``; the
    list of pages executed without data in ``_nb/nodata/nodata_pages.json``, for
    ``tests/book/test_book_html.py``.

``ipynb`` (``make notebooks``)
    The jupytext copies ``_nb/notebooks/<name>.ipynb`` of the MyST notebooks, which nbmake
    executes, all in one process (the command line tool started once per notebook costs
    about 2 s each).

``BIKEID_TOC`` may name another toc file (e.g. to build a few chapters while writing).

Any Sphinx warning (broken reference, missing figure, unknown citation) fails the build.
The elapsed time is printed at the end.
"""
from __future__ import annotations

import argparse
import json
import os
import re
import shutil
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
NODATA = ROOT / "_nb" / "nodata"

#: A notebook needs measured data when its source matches this: it loads runs, runs the
#: errata checks (some refit run 105) or uses the missing-data mechanism.
NEEDS_DATA = re.compile(r"\b(load_runs?|available_runs|check_all)\s*\("
                        r"|report\.missing|report import missing|needs_data")


def data_pages(notebooks: Path = ROOT / "notebooks") -> list[str]:
    """Stems of the MyST notebooks whose source needs measured data."""
    return sorted(p.stem for p in notebooks.glob("*.md") if NEEDS_DATA.search(p.read_text()))


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("mode", choices=["ipynb", "execute", "render", "nodata-execute", "nodata"])
    parser.add_argument("--output", default=None,
                        help="output folder (default book/_build; _nb/nodata/build for nodata)")
    args = parser.parse_args(argv)
    start = time.perf_counter()
    if args.mode == "ipynb":
        return _ipynb_copies(ROOT / "notebooks", ROOT / "_nb" / "notebooks")
    if args.mode == "nodata-execute":
        status = _nodata_execute()
        print(f"no-data execution {'OK' if status == 0 else 'FAILED'} in {time.perf_counter() - start:.1f} s "
              f"-> {NODATA / 'notebooks'}")
        return status

    from jupyter_book.sphinx import build_sphinx

    out = Path(args.output or (NODATA / "build" if args.mode == "nodata" else ROOT / "book" / "_build"))
    if out.exists():
        shutil.rmtree(out)  # a cold build every time: no stale pages or doctrees
    overrides = {"latex_individualpages": False, "external_toc_path": os.environ.get("BIKEID_TOC", str(ROOT / "book" / "_toc.yml"))}
    freshenv, swapped = True, []
    if args.mode == "execute":
        source = ROOT
    else:
        source = ROOT / "_nb"
        if not (source / "notebooks").is_dir():
            print(f"{source}/notebooks missing: run `make notebooks` and nbmake first", file=sys.stderr)
            return 2
        link = source / "book"
        if not link.exists():
            link.symlink_to(ROOT / "book", target_is_directory=True)
        overrides["nb_execution_mode"] = "off"
        # the executed copies are the sources here (book/_config.yml excludes notebooks/*.ipynb);
        # the same settings in render and nodata, so that nodata can reuse render's environment
        overrides["exclude_patterns"] = ["book/_build", "nodata", "**/.ipynb_checkpoints"]
    if args.mode == "nodata":
        try:
            swapped = _nodata_prepare(out)
        except FileNotFoundError as exc:
            print(exc, file=sys.stderr)
            return 2
        freshenv = False  # incremental: only the swapped pages are outdated

    try:
        result = build_sphinx(
            str(source),
            str(out / "html"),
            path_config=str(ROOT / "book" / "_config.yml"),
            confoverrides=overrides,
            noconfig=True,
            builder="html",
            freshenv=freshenv,
            warningiserror=True,
            keep_going=True,
            doctreedir=str(out / ".doctrees"),
        )
    finally:
        _restore(swapped)
    elapsed = time.perf_counter() - start
    status = "OK" if result == 0 else "FAILED"
    print(f"book build ({args.mode}) {status} in {elapsed:.1f} s -> {out / 'html'}")
    return 0 if result == 0 else 1


def _ipynb_copies(notebooks: Path, out: Path) -> int:
    """Write the ``.ipynb`` copy of every MyST notebook in ``notebooks`` into ``out``."""
    import jupytext

    from bikeid_core.files import write_text

    out.mkdir(parents=True, exist_ok=True)
    for md in sorted(notebooks.glob("*.md")):
        write_text(out / f"{md.stem}.ipynb", jupytext.writes(jupytext.read(md), fmt="ipynb"), overwrite=True)
    return 0


# --------------------------------------------------------------------------- no-data build


def _nodata_execute() -> int:
    """Execute the data pages without measured data into ``_nb/nodata/notebooks``."""
    import jupytext
    import nbformat
    from nbclient import NotebookClient
    from nbclient.exceptions import CellExecutionError

    if NODATA.exists():
        shutil.rmtree(NODATA)
    notebooks, empty, scratch = NODATA / "notebooks", NODATA / "empty_data", NODATA / "results"
    for folder in (notebooks, empty, scratch):
        folder.mkdir(parents=True)
    # the kernels inherit these: no measured run, and results/ left as the full build wrote it
    os.environ.update({"BIKEID_DATA_DIR": str(empty), "BIKEID_RESULTS_DIR": str(scratch)})
    os.environ.pop("BIKEID_REQUIRE_DATA", None)
    pages = data_pages()
    for stem in pages:
        t0 = time.perf_counter()
        nb = jupytext.read(ROOT / "notebooks" / f"{stem}.md")
        try:
            NotebookClient(nb, timeout=900, kernel_name="python3",
                           resources={"metadata": {"path": str(notebooks)}}).execute()
        except CellExecutionError as exc:
            print(f"{stem} failed without measured data:\n{exc}", file=sys.stderr)
            return 1
        nbformat.write(nb, notebooks / f"{stem}.ipynb")
        print(f"  {stem}: executed without data in {time.perf_counter() - t0:.1f} s")
    (NODATA / "nodata_pages.json").write_text(json.dumps(
        {"executed_without_data": [f"notebooks/{p}" for p in pages], "data_dir": str(empty)}, indent=1))
    return 0


def _nodata_prepare(out: Path) -> list[tuple[Path, Path]]:
    """Copy the render build to ``out`` and swap the data pages for their no-data executions."""
    render = ROOT / "book" / "_build"
    manifest = NODATA / "nodata_pages.json"
    if not (render / ".doctrees" / "environment.pickle").exists():
        raise FileNotFoundError(f"{render} has no environment: run `scripts/build_book.py render` first")
    if not manifest.exists():
        raise FileNotFoundError(f"{manifest} missing: run `scripts/build_book.py nodata-execute` first")
    shutil.copytree(render, out, symlinks=True)  # keeps mtimes: the other pages stay up to date
    saved = NODATA / "full"
    saved.mkdir(exist_ok=True)
    swapped = []
    for doc in json.loads(manifest.read_text())["executed_without_data"]:
        name = Path(doc).name + ".ipynb"
        full, nodata = ROOT / "_nb" / "notebooks" / name, NODATA / "notebooks" / name
        if not (full.exists() and nodata.exists()):
            _restore(swapped)
            raise FileNotFoundError(f"{full} or {nodata} missing: run nbmake and nodata-execute first")
        os.replace(full, saved / name)
        swapped.append((saved / name, full))
        shutil.copyfile(nodata, full)  # a newer mtime: the page is outdated for Sphinx
    return swapped


def _restore(swapped: list[tuple[Path, Path]]) -> None:
    """Put nbmake's executed copies back in ``_nb/notebooks``."""
    for saved, original in swapped:
        os.replace(saved, original)


if __name__ == "__main__":
    sys.exit(main())
