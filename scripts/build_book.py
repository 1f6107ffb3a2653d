"""Build the HTML book with Jupyter Book 1.x, strictly (-W --keep-going).

Two modes, one configuration (``book/_config.yml``) and one toc (``book/_toc.yml``):

``execute`` (``make book``)
    Sources are the MyST notebooks in ``notebooks/``; every notebook is executed
    (``execute_notebooks: force``) and a failing cell fails the build.
``render`` (``make test``)
    Sources are the copies in ``_nb/`` that nbmake has just executed (``--overwrite``);
    they are rendered without executing again. ``_nb/book`` links to ``book/`` so that
    the document names, and hence every cross-reference, are the same in both modes.

``BIKEID_TOC`` may name another toc file (e.g. to build a few chapters while writing).

Any Sphinx warning (broken reference, missing figure, unknown citation) fails the build.
The elapsed time is printed at the end.
"""
from __future__ import annotations

import argparse
import os
import shutil
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("mode", choices=["execute", "render"])
    parser.add_argument("--output", default=str(ROOT / "book" / "_build"))
    args = parser.parse_args(argv)

    from jupyter_book.sphinx import build_sphinx

    out = Path(args.output)
    if out.exists():
        shutil.rmtree(out)  # a cold build every time: no stale pages or doctrees
    overrides = {"latex_individualpages": False, "external_toc_path": os.environ.get("BIKEID_TOC", str(ROOT / "book" / "_toc.yml"))}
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
        # the executed copies are the sources here (book/_config.yml excludes notebooks/*.ipynb)
        overrides["exclude_patterns"] = ["book/_build", "**/.ipynb_checkpoints"]

    start = time.perf_counter()
    result = build_sphinx(
        str(source),
        str(out / "html"),
        path_config=str(ROOT / "book" / "_config.yml"),
        confoverrides=overrides,
        noconfig=True,
        builder="html",
        freshenv=True,
        warningiserror=True,
        keep_going=True,
        doctreedir=str(out / ".doctrees"),
    )
    elapsed = time.perf_counter() - start
    status = "OK" if result == 0 else "FAILED"
    print(f"book build ({args.mode}) {status} in {elapsed:.1f} s -> {out / 'html'}")
    return 0 if result == 0 else 1


if __name__ == "__main__":
    sys.exit(main())
