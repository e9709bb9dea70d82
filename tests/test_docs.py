"""The documentation builds from the sources with no warning (``-W``), every public name
has its page, every CLI command its page, every gallery example runs and shows its
figures, and the pages render in headless Chromium (as tests/test_scripts.py renders the
report) with no console error and every image loaded."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
CHROMIUM = "/usr/bin/chromium"

# one build for the module's tests, on one pytest-xdist worker: the build writes its
# generated pages (autosummary, gallery, CLI) into docs/
pytestmark = [pytest.mark.slow, pytest.mark.xdist_group("docs")]


@pytest.fixture(scope="module")
def built(tmp_path_factory) -> Path:
    """The HTML, built by the README's command into a fresh directory (a fresh
    environment: no pickled state from an earlier build). ``SHEAROPT_DOCS_HTML`` names
    the output of that same command run just before (``.ci/run`` builds the docs with
    ``-W`` first): its pages are checked instead of building them again."""
    given = os.environ.get("SHEAROPT_DOCS_HTML")
    if given:
        html = Path(given)
        assert (html / "index.html").exists(), f"SHEAROPT_DOCS_HTML={given}: no index.html"
        return html
    pytest.importorskip("sphinx", reason='sphinx is not installed: pip install -e ".[docs]"')
    pytest.importorskip("numpydoc", reason='numpydoc is not installed: pip install -e ".[docs]"')
    pytest.importorskip(
        "sphinx_gallery", reason='sphinx-gallery is not installed: pip install -e ".[docs]"'
    )
    out = tmp_path_factory.mktemp("docs")
    html, doctrees = out / "html", out / "doctrees"
    cmd = [sys.executable, "-m", "sphinx", "-W", "--keep-going", "-b", "html"]
    cmd += ["-d", str(doctrees), str(DOCS), str(html)]
    env = dict(os.environ, MPLBACKEND="agg")
    run = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, env=env, timeout=600)
    assert run.returncode == 0, run.stdout[-3000:] + run.stderr[-6000:]
    assert "WARNING" not in run.stderr and "ERROR" not in run.stderr, run.stderr[-6000:]
    return html


def test_every_public_name_has_a_page(built):
    import shearopt

    missing = []
    for name in shearopt.__all__:
        page = built / "api" / "generated" / f"shearopt.{name}.html"
        if not page.exists() or f'id="shearopt.{name}"' not in page.read_text():
            missing.append(name)
    assert missing == [], f"public names without a page and anchor: {missing}"
    # and the reference links to each of them
    public = (built / "api" / "public.html").read_text()
    assert all(f"generated/shearopt.{name}.html" in public for name in shearopt.__all__)


def test_every_cli_command_has_a_page(built):
    import html
    import re

    from shearopt.cli import build_parser

    def text_of(page: Path) -> str:
        return html.unescape(re.sub(r"<[^>]+>", "", page.read_text()))

    parser = build_parser()
    (sub,) = [a for a in parser._actions if a.dest == "command"]
    pages = {f.stem: text_of(f) for f in (built / "cli" / "generated").glob("*.html")}
    for name, p in sub.choices.items():
        if name in pages:
            text = pages[name]
            assert f"shearopt {name}" in text, name
        else:  # an alias (design's optimize): named on the page of the command it runs
            (owner,) = [
                n for n in pages if sub.choices[n].get_default("func") is p.get_default("func")
            ]
            text = pages[owner]
            assert re.search(rf"Aliases:.*shearopt {name}", text), (name, owner)
        # every option of the command is on its page
        for action in p._actions:
            for opt in action.option_strings:
                if opt not in ("-h", "--help"):
                    assert opt in text, (name, opt)


def test_every_gallery_example_ran_and_shows_its_figures(built):
    examples = sorted((DOCS / "examples").glob("plot_*.py"))
    assert len(examples) >= 3
    for ex in examples:
        page = built / "gallery" / f"{ex.stem}.html"
        text = page.read_text()
        assert "sphx-glr-single-img" in text or "sphx-glr-multi-img" in text, ex.name
        # the printed output of the run is on the page
        assert "sphx-glr-script-out" in text, ex.name


def _render(page: Path) -> tuple[list, list]:
    """Open a page in headless Chromium (Debian's package, driven by playwright): its
    images as [complete, natural width] and its console and page errors."""
    pw = pytest.importorskip("playwright.sync_api", reason="playwright is not installed")
    with pw.sync_playwright() as p:
        browser = p.chromium.launch(executable_path=CHROMIUM, args=["--no-sandbox"])
        try:
            tab = browser.new_page()
            errors: list[str] = []
            tab.on("console", lambda m: errors.append(m.text) if m.type == "error" else None)
            tab.on("pageerror", lambda e: errors.append(str(e)))
            tab.goto(page.resolve().as_uri())
            tab.wait_for_load_state("load")
            imgs = tab.eval_on_selector_all(
                "img", "els => els.map(e => [e.src, e.complete, e.naturalWidth])"
            )
        finally:
            browser.close()
    return imgs, errors


def test_pages_render_in_headless_chromium(built):
    if not os.path.exists(CHROMIUM):
        pytest.skip(f"no {CHROMIUM}: install Debian's chromium package to render the docs")
    pages = [built / "index.html", built / "gallery" / "index.html"]
    pages += sorted((built / "gallery").glob("plot_*.html"))
    n_images = {}
    for page in pages:
        imgs, errors = _render(page)
        assert errors == [], (page.name, errors)
        assert all(done and width > 0 for _, done, width in imgs), (page.name, imgs)
        n_images[page.relative_to(built).as_posix()] = len(imgs)
    # the gallery's thumbnails and each example's figures are images that loaded
    examples = sorted((DOCS / "examples").glob("plot_*.py"))
    assert n_images["gallery/index.html"] >= len(examples)
    assert all(n_images[f"gallery/{ex.stem}.html"] >= 1 for ex in examples), n_images
