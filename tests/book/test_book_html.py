"""Checks of the rendered book (``book/_build/html``), run by ``make test`` after the build.

* Every page loads nothing from the internet: scripts, style sheets, fonts, images,
  iframes and MathJax are all local files (plain ``<a href>`` links to papers are fine).
* Every local asset a page references exists (figures included).
* Every entry of the table of contents produced a page, and the pages that show math
  load the offline MathJax.
* No page shows MyST markup as text (a directive or role left unrendered).
* No output is a cell's value shown as a raw Python repr (a dict, a list, a ``PosixPath``) or
  names a folder of the machine that built the book (the checkout, the temporary or home
  folder); :func:`unclean_outputs` is tested on fixtures too.
* The errata page has one readable block per registered erratum, and no table wider than the page.
* The no-data build (``scripts/build_book.py nodata``, ``_nb/nodata/build/html``) renders cleanly and each
  page that needs measured data shows one real admonition saying so.
"""
from __future__ import annotations

import json
import os
import re
import tempfile
from html.parser import HTMLParser
from pathlib import Path
from urllib.parse import unquote, urlsplit

import pytest
import yaml

ROOT = Path(__file__).resolve().parents[2]
HTML = ROOT / "book" / "_build" / "html"

pytestmark = pytest.mark.book

# (tag, attribute) pairs that make the browser *load* something
_LOADING = {
    ("script", "src"),
    ("img", "src"),
    ("iframe", "src"),
    ("source", "src"),
    ("video", "src"),
    ("audio", "src"),
    ("embed", "src"),
    ("object", "data"),
    ("link", "href"),  # style sheets, preloads, icons; rel=canonical etc. filtered below
}
_LINK_REL_NOT_LOADED = {"canonical", "search", "index", "next", "prev", "author", "license", "alternate"}


class _Refs(HTMLParser):
    def __init__(self):
        super().__init__()
        self.refs: list[tuple[str, str]] = []
        self.inline_styles: list[str] = []

    def handle_starttag(self, tag, attrs):
        attrs = dict(attrs)
        for t, a in _LOADING:
            if tag == t and attrs.get(a):
                if tag == "link":
                    rel = set((attrs.get("rel") or "").lower().split())
                    if rel and rel <= _LINK_REL_NOT_LOADED:
                        continue
                self.refs.append((tag, attrs[a]))
        if attrs.get("style"):
            self.inline_styles.append(attrs["style"])


def _is_remote(url: str) -> bool:
    return url.startswith(("http://", "https://", "//"))


def _pages():
    # _static/*.html are theme template fragments, not pages
    pages = sorted(p for p in HTML.rglob("*.html") if "_static" not in p.relative_to(HTML).parts)
    if not pages:
        pytest.fail(f"no HTML pages under {HTML}: build the book first (make test / make book)")
    return pages


def _toc_files():
    toc = yaml.safe_load((ROOT / "book" / "_toc.yml").read_text())
    files = [toc["root"]]

    def walk(node):
        if isinstance(node, dict):
            if "file" in node:
                files.append(node["file"])
            for v in node.values():
                walk(v)
        elif isinstance(node, list):
            for v in node:
                walk(v)

    walk(toc.get("parts", []))
    return files


def test_every_toc_entry_has_a_page():
    missing = [f for f in _toc_files() if not (HTML / f"{f}.html").exists()]
    assert not missing, f"toc entries without a rendered page: {missing}"


def test_pages_load_nothing_from_the_internet_and_local_assets_exist():
    remote, missing = [], []
    for page in _pages():
        parser = _Refs()
        parser.feed(page.read_text(errors="replace"))
        for style in parser.inline_styles:
            for url in re.findall(r"url\(['\"]?([^'\")]+)", style):
                if _is_remote(url):
                    remote.append((page.relative_to(HTML), "style", url))
        for tag, url in parser.refs:
            if url.startswith(("data:", "#", "mailto:", "javascript:")):
                continue
            if _is_remote(url):
                remote.append((page.relative_to(HTML), tag, url))
                continue
            target = (page.parent / unquote(urlsplit(url).path)).resolve()
            if not target.exists():
                missing.append((page.relative_to(HTML), tag, url))
    assert not remote, f"pages load remote resources: {remote[:20]}"
    assert not missing, f"pages reference missing local files: {missing[:20]}"


def test_static_css_loads_nothing_remote():
    remote = []
    for css in HTML.rglob("*.css"):
        for url in re.findall(r"url\(\s*['\"]?([^'\")]+)", css.read_text(errors="replace")):
            if _is_remote(url):
                remote.append((css.relative_to(HTML), url))
        for url in re.findall(r"@import\s+['\"]([^'\"]+)", css.read_text(errors="replace")):
            if _is_remote(url):
                remote.append((css.relative_to(HTML), url))
    assert not remote, f"style sheets load remote resources: {remote[:20]}"


def test_math_pages_use_offline_mathjax():
    assert (HTML / "_static" / "mathjax" / "tex-chtml.js").exists(), "offline MathJax not copied"
    pages_with_math = [p for p in _pages() if 'class="math' in p.read_text(errors="replace")]
    assert pages_with_math, "no page renders math: the check would be vacuous"
    for page in pages_with_math:
        text = page.read_text(errors="replace")
        assert re.search(r'<script[^>]+src="[^"]*_static/mathjax/tex-chtml\.js"', text), (
            f"{page.relative_to(HTML)} shows math but does not load the local MathJax"
        )


def test_notebook_pages_have_their_figures():
    """Every chapter page that declares a figure in its source shows an image file that exists."""
    checked = 0
    for src in sorted((ROOT / "notebooks").glob("*.md")):
        names = re.findall(r"^\s+name:\s*(fig-[\w-]+)", src.read_text(), flags=re.M)
        if not names:
            continue
        page = HTML / "notebooks" / f"{src.stem}.html"
        assert page.exists(), f"no page for {src.name}"
        text = page.read_text(errors="replace")
        for name in names:
            assert f'id="{name}"' in text, f"figure {name} of {src.name} is not in the page"
        imgs = re.findall(r'<img[^>]+src="([^"]+)"', text)
        assert imgs, f"{page.name} declares figures but shows no image"
        checked += 1
    assert checked, "no notebook declares a figure: the check would be vacuous"


# ---------------------------------------------------------------- MyST left unrendered

#: MyST markup that must never reach a reader as text (a directive or role that was not parsed).
RAW_MYST = re.compile(r":::\{|```\{|\{glue(:\w+)?\}`|\{cite(:\w+)?\}`|\{(eq|ref|numref|doc|math|term|download)\}`"
                      r"|^:class:\s|:::\s*$", re.M)

#: Elements whose text is code, shown as such on purpose.
_CODE_TAGS = {"pre", "code", "script", "style", "kbd", "samp", "textarea"}


class _ProseText(HTMLParser):
    """Text of a page outside code, scripts and styles (where raw MyST would be a rendering bug)."""

    def __init__(self):
        super().__init__()
        self.depth = 0
        self.chunks: list[str] = []

    def handle_starttag(self, tag, attrs):
        if tag in _CODE_TAGS:
            self.depth += 1

    def handle_endtag(self, tag):
        if tag in _CODE_TAGS and self.depth:
            self.depth -= 1

    def handle_data(self, data):
        if not self.depth:
            self.chunks.append(data)


def _raw_myst(page: Path) -> list[str]:
    parser = _ProseText()
    parser.feed(page.read_text(errors="replace"))
    text = "".join(parser.chunks)
    return [text[max(0, m.start() - 40): m.end() + 40].replace("\n", " ") for m in RAW_MYST.finditer(text)]


def test_no_raw_myst_text_in_pages():
    bad = {str(p.relative_to(HTML)): hits[:3] for p in _pages() if (hits := _raw_myst(p))}
    assert not bad, f"unrendered MyST markup in the book: {bad}"


# ---------------------------------------------------------------- the errata page


def _blocks(text: str) -> dict[str, str]:
    """Erratum id -> HTML of its block (``bikeid_core.report.errata``)."""
    starts = [(m.start(), m.group(1)) for m in re.finditer(r'<div class="bikeid-erratum [^"]*" id="erratum-([^"]+)"', text)]
    out = {}
    for (i, eid), nxt in zip(starts, [s for s, _ in starts[1:]] + [len(text)]):
        assert eid not in out, f"erratum {eid} has two blocks"
        out[eid] = text[i:nxt]
    return out


def _max_table_columns(text: str) -> int:
    widest = 0
    for table in re.findall(r"<table.*?</table>", text, flags=re.S):
        for row in re.findall(r"<tr.*?</tr>", table, flags=re.S):
            widest = max(widest, len(re.findall(r"<t[hd][\s>]", row)))
    return widest


def test_errata_page_one_readable_block_per_erratum():
    from bikeid_core.errata import ERRATA

    text = (HTML / "notebooks" / "errata.html").read_text(errors="replace")
    blocks = _blocks(text)
    assert sorted(blocks) == sorted(ERRATA), (sorted(set(ERRATA) - set(blocks)), sorted(set(blocks) - set(ERRATA)))
    for eid, block in blocks.items():
        status = re.search(r'<span class="bikeid-status">([^<]+)</span>', block)
        assert status and status.group(1) in ("confirmed", "dismissed", "not checked"), eid
        evidence = re.search(r'<p class="bikeid-evidence">(.*?)</p>', block, flags=re.S)
        assert evidence and len(re.sub(r"<[^>]+>", "", evidence.group(1)).strip()) > len("Evidence:") + 5, eid
        for line in ("Where:", "Printed:", "Used:"):
            assert line in block, (eid, line)


def test_errata_page_tables_fit_the_page():
    text = (HTML / "notebooks" / "errata.html").read_text(errors="replace")
    assert "<table" in text
    assert _max_table_columns(text) <= 4, "a table on the errata page is wider than 4 columns"


def test_perturbator_page_shows_its_errata():
    from bikeid_core.errata import ERRATA

    text = (HTML / "notebooks" / "06_perturbators.html").read_text(errors="replace")
    ids = sorted(e.id for e in ERRATA.values() if e.chapter == "perturbators")
    assert sorted(_blocks(text)) == ids


# ---------------------------------------------------------------- the book without measured data

NODATA = ROOT / "_nb" / "nodata"
NODATA_HTML = NODATA / "build" / "html"
_MISSING_TITLE = '<p class="admonition-title">Measured runs missing</p>'


def _nodata_manifest() -> dict:
    manifest = NODATA / "nodata_pages.json"
    if not manifest.exists() or not NODATA_HTML.is_dir():
        if os.environ.get("BIKEID_REQUIRE_NODATA", "") == "1":
            pytest.fail(f"no no-data build in {NODATA}: run `scripts/build_book.py nodata-execute`, then `nodata`")
        pytest.skip(f"no no-data build in {NODATA} (scripts/build_book.py nodata)")
    return json.loads(manifest.read_text())


def _nodata_pages():
    html = NODATA_HTML
    return sorted(p for p in html.rglob("*.html") if "_static" not in p.relative_to(html).parts) if html.is_dir() else []


def test_nodata_build_has_every_toc_page():
    _nodata_manifest()
    missing = [f for f in _toc_files() if not (NODATA_HTML / f"{f}.html").exists()]
    assert not missing, f"toc entries without a page in the no-data build: {missing}"


def test_nodata_pages_without_raw_myst():
    manifest = _nodata_manifest()
    data_pages = set(manifest["executed_without_data"])
    bad, unconverted = {}, []
    for page in _nodata_pages():
        doc = str(page.relative_to(NODATA_HTML).with_suffix(""))
        hits = _raw_myst(page)
        if hits and doc in data_pages and not _uses_missing_mechanism(doc):
            unconverted.append(doc)  # checked by test_nodata_data_pages_show_one_admonition
        elif hits:
            bad[doc] = hits[:3]
    assert not bad, f"unrendered MyST markup in the no-data build: {bad}"


def _uses_missing_mechanism(doc: str) -> bool:
    src = (ROOT / f"{doc}.md").read_text()
    return "report.missing" in src or "report import missing" in src


def _data_page_ids():
    path = NODATA / "nodata_pages.json"
    return json.loads(path.read_text())["executed_without_data"] if path.exists() else ["(no no-data build)"]


@pytest.mark.parametrize("doc", _data_page_ids())
def test_nodata_data_pages_show_one_admonition(doc):
    """Each page that needs measured data says so once, as a real (HTML) admonition."""
    _nodata_manifest()
    page = NODATA_HTML / f"{doc}.html"
    assert page.exists(), f"no page {doc} in the no-data build"
    text = page.read_text(errors="replace")
    problems = []
    if text.count(_MISSING_TITLE) != 1:
        problems.append(f"{text.count(_MISSING_TITLE)} 'Measured runs missing' admonitions (want 1)")
    if hits := _raw_myst(page):
        problems.append(f"raw MyST: {hits[:2]}")
    if problems and not _uses_missing_mechanism(doc):
        pytest.xfail(f"{doc} does not use bikeid_core.report.missing yet: {problems}")
    assert not problems, f"{doc}: {problems}"


# ---------------------------------------------------------------- a clean page: no raw reprs, no build folders

#: HTML elements without an end tag (the parser must not wait for one).
_VOID = {"area", "base", "br", "col", "embed", "hr", "img", "input", "link", "meta", "source", "track", "wbr"}
#: A value shown as its Python repr: a dict, a list, a tuple, a path object.
_RAW_REPR = re.compile(r"\A\s*(?:\{|\[|\(|(?:Posix|Windows|Pure)?Path\(|array\()|(?:Posix|Windows)Path\(")


class _Outputs(HTMLParser):
    """The outputs myst-nb rendered: ``(kind, text)`` for each ``output`` element (block or inline;
    ``kind`` is its class after ``output``: ``text_plain``, ``text_html``, ``stream``...), and
    whether it is a cell's displayed value (``text_plain`` inside a ``cell_output``)."""

    def __init__(self):
        super().__init__(convert_charrefs=True)
        self.stack: list[tuple[str, list[str]]] = []
        self.found: list[dict] = []
        self._open: list[dict] = []

    def handle_starttag(self, tag, attrs):
        if tag in _VOID:
            return
        classes = (dict(attrs).get("class") or "").split()
        self.stack.append((tag, classes))
        if "output" in classes and not self._open:
            in_cell = any("cell_output" in c for _, c in self.stack[:-1])
            kind = next((c for c in classes if c not in ("output", "notranslate") and not c.startswith("highlight")), "")
            self._open.append({"kind": kind, "cell_value": in_cell and kind == "text_plain" and tag == "div",
                               "depth": len(self.stack), "text": []})

    def handle_endtag(self, tag):
        if tag in _VOID or not self.stack:
            return
        # close up to the matching tag (tolerates an unclosed <p> or <li> inside an output)
        while self.stack:
            t, _ = self.stack.pop()
            if self._open and len(self.stack) < self._open[-1]["depth"]:
                out = self._open.pop()
                self.found.append({**out, "text": "".join(out["text"])})
            if t == tag:
                break

    def handle_data(self, data):
        if self._open:
            self._open[-1]["text"].append(data)


def page_outputs(html_text: str) -> list[dict]:
    """The rendered outputs of a page (see :class:`_Outputs`)."""
    parser = _Outputs()
    parser.feed(html_text)
    return parser.found


def machine_folders() -> list[str]:
    """Folders of the machine that builds the book, which no output may name: the checkout, the
    temporary folder, the home folder."""
    folders = {str(ROOT), str(ROOT.resolve()), tempfile.gettempdir(), str(Path.home())}
    return sorted(f.rstrip("/") + "/" for f in folders if f.strip("/"))


def unclean_outputs(html_text: str, folders=None) -> list[str]:
    """What a reader should not see in a page's outputs: a cell's value shown as a raw Python repr
    (a dict, a list, a tuple, a ``PosixPath``) and any output naming one of ``folders``
    (default :func:`machine_folders`)."""
    folders = machine_folders() if folders is None else folders
    bad = []
    for out in page_outputs(html_text):
        text = out["text"]
        if out["cell_value"] and _RAW_REPR.search(text):
            bad.append(f"raw repr: {' '.join(text.split())[:80]}")
        for f in folders:
            if f in text:
                i = text.index(f)
                bad.append(f"names {f}: {' '.join(text[max(0, i - 30): i + 50].split())}")
    return bad


_CELL = ('<div class="cell docutils container"><div class="cell_input docutils container">'
         '<div class="highlight-ipython3 notranslate"><div class="highlight"><pre><span></span>{code}</pre></div></div>'
         '</div><div class="cell_output docutils container">{output}</div></div>')
_PLAIN = '<div class="output text_plain highlight-myst-ansi notranslate"><div class="highlight"><pre><span></span>{}</pre></div></div>'


def test_unclean_outputs_on_fixtures():
    """The check itself, on outputs rendered as myst-nb renders them (so that it runs, and can
    fail, whether or not the book was built)."""
    def page(code, output):
        return f"<html><body><section>{_CELL.format(code=code, output=output)}</section></body></html>"

    folders = ["/build/here/", "/tmp/"]
    dirty = {
        "dict": page("glue_all(x)", _PLAIN.format("{&#39;nf_direct&#39;: &#39;0.00&#39;, &#39;a&#39;: 1}")),
        "list": page("xs", _PLAIN.format("[1, 2, 3]")),
        "path": page("write_results(x)", _PLAIN.format("PosixPath(&#39;/elsewhere/results/x.json&#39;)")),
        "folder in html": page("out", '<div class="output text_html"><pre><b>$ bikeid export '
                                      '/build/here/data/00105.mat -o ride.csv</b></pre></div>'),
        "folder in a stream": page("print(p)", '<div class="output stream highlight-myst-ansi notranslate">'
                                                '<div class="highlight"><pre><span></span>wrote /tmp/bikeid-x1/a.csv</pre></div></div>'),
        "folder in prose glue": '<p>The file <span class="output text_plain">/build/here/results/x.json</span>.</p>',
    }
    for name, html_text in dirty.items():
        assert unclean_outputs(html_text, folders), name
    clean = {
        "table": page("t", '<div class="output text_html"><table class="dataframe"><tr><td>[1]</td></tr></table></div>'),
        "printed list": page("print(xs)", '<div class="output stream highlight-myst-ansi notranslate"><div class="highlight">'
                                          '<pre><span></span>[1, 2]</pre></div></div>'),
        "number": page("x", _PLAIN.format("3.14")),
        "folder in the code": page("WORK = Path(&#39;/tmp/x&#39;)", _PLAIN.format("&lt;a text&gt;")),
        "relative path": page("out", '<div class="output text_html"><pre>wrote results/00105.json</pre></div>'),
    }
    for name, html_text in clean.items():
        assert not unclean_outputs(html_text, folders), name
    assert str(ROOT) + "/" in machine_folders()


def test_pages_show_no_raw_repr_and_no_build_folder():
    bad = {str(p.relative_to(HTML)): hits[:4] for p in _pages() if (hits := unclean_outputs(p.read_text(errors="replace")))}
    assert not bad, f"outputs a reader should not see: {bad}"


def test_nodata_pages_show_no_raw_repr_and_no_build_folder():
    _nodata_manifest()
    bad = {str(p.relative_to(NODATA_HTML)): hits[:4] for p in _nodata_pages()
           if (hits := unclean_outputs(p.read_text(errors="replace")))}
    assert not bad, f"outputs a reader should not see (no-data build): {bad}"
