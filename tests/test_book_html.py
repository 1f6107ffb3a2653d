"""Checks of the rendered book (``book/_build/html``), run by ``make test`` after the build.

* Every page loads nothing from the internet: scripts, style sheets, fonts, images,
  iframes and MathJax are all local files (plain ``<a href>`` links to papers are fine).
* Every local asset a page references exists (figures included).
* Every entry of the table of contents produced a page, and the pages that show math
  load the offline MathJax.
"""
from __future__ import annotations

import re
from html.parser import HTMLParser
from pathlib import Path
from urllib.parse import unquote, urlsplit

import pytest
import yaml

ROOT = Path(__file__).resolve().parents[1]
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
