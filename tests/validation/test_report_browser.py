"""The validation report in a real browser and on paper: report.html in headless Chromium, report.pdf.

The report is the stand-in models' (conftest ``fake_report``: every section, figures drawn; no real model
runs). Chromium is Debian's ``chromium`` package (or ``$ROPEWAY_CHROMIUM``). `.ci/run` installs it and sets
ROPEWAY_REQUIRE_CHROMIUM=1, so in CI a missing browser fails these tests with the reason; elsewhere they are
skipped with it. The tests that need no browser (the missing backend, a failing print) always run.
"""

import base64
import json
import os
import re
import struct

import pytest
from fake_core import stand_in_families

from ropeway_spec.errors import OutputError
from ropeway_spec.scenario import load_scenario
from ropeway_xcheck import cli, validate_cmd
from validation import api, browser
from validation.sections import liftoff

REQUIRE_ENV = "ROPEWAY_REQUIRE_CHROMIUM"
#: A4, 210 mm x 297 mm, in PDF points (1/72 inch).
A4_PT = (210 / 25.4 * 72, 297 / 25.4 * 72)
#: Chromium lays a page out in CSS pixels (0.75 pt) and writes its size rounded to them: 594.96 x 841.92 pt.
PAGE_TOL_PT = 1.0
#: The width and height inside the report's @page margins (12 mm at the sides, 14 + 16 mm at top and bottom)
#: in CSS pixels (96 per inch), where the print layout is measured.
CONTENT_PX = ((210 - 24) / 25.4 * 96, (297 - 30) / 25.4 * 96)

FIGURES_JS = """JSON.stringify({
  images: Array.from(document.images, i => [i.alt, i.complete, i.naturalWidth, i.naturalHeight]),
  figuresWithoutImage: document.querySelectorAll('figure:not(:has(img))').length,
  otherMedia: document.querySelectorAll('svg, canvas, object, embed, iframe, video, picture').length,
  missingFigureText: document.body.innerText.includes('[missing figure'),
})"""

PRINT_JS = """JSON.stringify({
  folded: Array.from(document.querySelectorAll('details'),
                     d => Array.from(d.children).filter(c => c.tagName !== 'SUMMARY').every(c => c.checkVisibility())),
  scrollWidth: document.documentElement.scrollWidth,
  widest: Math.max(...Array.from(document.querySelectorAll('body *'), e => e.getBoundingClientRect().right)),
  tallestImage: Math.max(...Array.from(document.images, i => i.getBoundingClientRect().height)),
})"""


@pytest.fixture(scope="session")
def chromium():
    """The browser executable; a failure in CI (REQUIRE_ENV set), a skip elsewhere, when there is none.
    Session-scoped, and named before ``fake_report``, so that a skip comes before the report is built."""
    try:
        return browser.require_chromium("the browser tests")
    except Exception as exc:
        if os.environ.get(REQUIRE_ENV):
            pytest.fail(f"{exc} ({REQUIRE_ENV} is set, as .ci/run does: these tests must run)")
        pytest.skip(str(exc))


@pytest.fixture(scope="module")
def chrome(chromium):
    """One headless Chromium for the module's pages."""
    with browser.launch(chromium) as running:
        yield running


def _page(chrome, html, media="screen"):
    """A new tab with ``html`` loaded, laid out as ``media`` (print: at the width inside the A4 margins)."""
    session = chrome.open(html)
    if media == "print":
        width, height = (round(v) for v in CONTENT_PX)
        metrics = {"width": width, "height": height, "deviceScaleFactor": 1, "mobile": False}
        chrome.call("Emulation.setDeviceMetricsOverride", metrics, session)
        chrome.call("Emulation.setEmulatedMedia", {"media": "print"}, session)
    return session


def _png_sizes(html_text):
    """(width, height) of every inline PNG of a page, in document order, from each PNG's IHDR chunk."""
    sizes = []
    for data in re.findall(r"data:image/png;base64,([A-Za-z0-9+/=]+)", html_text):
        head = base64.b64decode(data[:44])
        assert head[:8] == b"\x89PNG\r\n\x1a\n", "an inline image that is no PNG"
        sizes.append(struct.unpack(">II", head[16:24]))
    return sizes


def test_every_figure_of_the_report_loads_in_chromium_at_its_size(chromium, chrome, fake_report):
    # Every <img> decoded to the pixel size its PNG declares (so none is broken or empty), every <figure>
    # holds an image, no Markdown figure was missing, and the report uses no other media elements.
    html = fake_report.out / "report.html"
    session = _page(chrome, html)
    found = json.loads(chrome.evaluate(session, FIGURES_JS))
    expected = _png_sizes(html.read_text())
    figures = [f for s in fake_report.sections for f in s.figures]
    assert len(found["images"]) == len(expected) >= len(figures) > 20
    for (alt, complete, width, height), size in zip(found["images"], expected):
        assert complete and width > 0 and height > 0, f"{alt} did not load"
        assert (width, height) == size, alt
    assert found["figuresWithoutImage"] == 0 and found["otherMedia"] == 0
    assert not found["missingFigureText"]


def test_the_report_has_no_console_errors(chromium, chrome, fake_report):
    session = _page(chrome, fake_report.out / "report.html")
    chrome.evaluate(session, "true")  # a round trip: the events sent before it have arrived
    assert chrome.errors(session) == []


def test_on_paper_the_folded_tables_open_and_every_figure_fits_the_page(chromium, chrome, fake_report):
    # In print every <details> (the per-section check tables, folded on screen when they pass) is open,
    # nothing is wider than the A4 text width, and no figure is taller than a page.
    html = fake_report.out / "report.html"
    screen = json.loads(chrome.evaluate(_page(chrome, html), PRINT_JS))
    paper = json.loads(chrome.evaluate(_page(chrome, html, "print"), PRINT_JS))
    with_checks = sum(bool(s.checks) for s in fake_report.sections)
    assert screen["folded"] == [False] * with_checks  # the control: on screen they are folded (all pass)
    assert paper["folded"] == [True] * with_checks
    width, height = CONTENT_PX
    assert paper["scrollWidth"] <= round(width) and paper["widest"] <= round(width) + 0.5
    assert 0 < paper["tallestImage"] < height


def test_the_page_checks_catch_a_broken_image_and_console_errors(tmp_path, chrome):
    # The checks above are not vacuous: a missing file, a damaged PNG, console.error and an uncaught
    # exception each show.
    page = tmp_path / "bad.html"
    page.write_text(
        "<!DOCTYPE html><html><body><figure><img alt='gone' src='gone.png'></figure>"
        "<img alt='damaged' src='data:image/png;base64,iVBORw0KGgoAAAA='>"
        "<script>console.error('drawn wrong'); throw new Error('thrown');</script></body></html>"
    )
    session = _page(chrome, page)
    images = json.loads(chrome.evaluate(session, FIGURES_JS))["images"]
    assert [(alt, width) for alt, _, width, _ in images] == [("gone", 0), ("damaged", 0)]
    errors = " | ".join(chrome.errors(session))
    assert "drawn wrong" in errors and "thrown" in errors and "gone.png" in errors


# --- report.pdf -----------------------------------------------------------------------------------------

PAGE = re.compile(rb"/Type\s*/Page(?![A-Za-z])")
PAGES = re.compile(rb"/Type\s*/Pages(?![A-Za-z])")
BOX = re.compile(rb"/MediaBox\s*\[\s*([-\d.]+)\s+([-\d.]+)\s+([-\d.]+)\s+([-\d.]+)\s*\]")
COUNT = re.compile(rb"/Count\s+(\d+)")


def _in_object(pattern, data, at):
    """``pattern`` searched in the PDF object around offset ``at`` (from its ``obj`` to its ``endobj``)."""
    return pattern.search(data, data.rfind(b" obj", 0, at), data.find(b"endobj", at))


def pdf_pages(data):
    """(width, height) in pt of every page of a PDF whose objects are plain text (as Chromium writes them),
    each page with its own /MediaBox; and the page count its page tree declares (the root's, the largest
    /Count of the /Pages nodes: Chromium builds a tree of them)."""
    sizes = []
    for page in PAGE.finditer(data):
        box = _in_object(BOX, data, page.start())
        assert box, "a page without its own MediaBox"
        x0, y0, x1, y1 = map(float, box.groups())
        sizes.append((x1 - x0, y1 - y0))
    counts = [int(m.group(1)) for node in PAGES.finditer(data) if (m := _in_object(COUNT, data, node.start()))]
    return sizes, max(counts, default=None)


def _small(monkeypatch, tmp_path, **kwargs):
    """validate() of the stand-ins with only the lift-off section (one figure, seconds)."""
    monkeypatch.setattr(api, "SECTIONS", (liftoff,))
    scenario = load_scenario("reference").with_values(**{"simulation.duration": 0.4})
    with stand_in_families():
        return api.validate(scenario, tmp_path / "v", True, "ropeway validate --quick --pdf", n_workers=1, **kwargs)


def test_validate_pdf_writes_an_a4_report_of_several_pages(tmp_path, monkeypatch, chromium):
    report = _small(monkeypatch, tmp_path, pdf=True)
    data = (report.out / "report.pdf").read_bytes()
    assert data.startswith(b"%PDF-") and data.rstrip().endswith(b"%%EOF")
    sizes, declared = pdf_pages(data)
    # The first page, then one per section heading (Summary ... shares it), All checks, Runs: at least 3.
    assert len(sizes) == declared >= 3
    for width, height in sizes:
        assert abs(width - A4_PT[0]) < PAGE_TOL_PT and abs(height - A4_PT[1]) < PAGE_TOL_PT, (width, height)


def test_a_failing_pdf_step_leaves_the_old_folder_as_it_was(tmp_path, monkeypatch):
    # A "browser" that ends at once: the validation runs, the print fails, OutputError names the cause,
    # and the folder keeps its old files (no report, no PDF, no staging folder left beside it).
    monkeypatch.setenv(browser.CHROMIUM_ENV, "/bin/false")
    old = tmp_path / "v"
    old.mkdir()
    (old / "old.txt").write_text("from before")
    with pytest.raises(OutputError, match="Chromium ended unexpectedly"):
        _small(monkeypatch, tmp_path, pdf=True)
    assert sorted(p.name for p in old.iterdir()) == ["cache", "old.txt"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["v"]


def test_the_cli_maps_a_failed_print_to_exit_1_with_one_line(monkeypatch, tmp_path, capsys):
    def failing(*args, **kwargs):
        raise OutputError("report.html: the page has errors in Chromium:\nconsole: x")

    monkeypatch.setattr(api, "validate", failing)
    monkeypatch.setenv(browser.CHROMIUM_ENV, "/bin/true")
    assert cli.main(["validate", "--quick", "--pdf", "--out", str(tmp_path / "v")]) == 1
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "ropeway: error: report.html: the page has errors" in err


@pytest.mark.parametrize("form", [["--quick"], ["level1"], ["cableway"], ["all", "--quick"]])
@pytest.mark.parametrize("browser_env", [None, "/nonexistent/chromium"])
def test_validate_pdf_without_a_browser_is_bad_input_before_any_run(form, browser_env, tmp_path, monkeypatch, capsys):
    # No Chromium on PATH (PATH holds an empty folder) or ROPEWAY_CHROMIUM naming no executable: exit 2,
    # one line naming --pdf, no validation started, nothing written.
    def no_run(*args, **kwargs):
        raise AssertionError("a validation started")

    for name in ("validate_cableway", "validate_all"):
        monkeypatch.setattr(validate_cmd, name, no_run)
    monkeypatch.setattr(api, "validate", no_run)
    monkeypatch.setenv("PATH", str(tmp_path / "empty"))
    if browser_env:
        monkeypatch.setenv(browser.CHROMIUM_ENV, browser_env)
    else:
        monkeypatch.delenv(browser.CHROMIUM_ENV, raising=False)
    out = tmp_path / "v"
    assert cli.main(["validate", *form, "--pdf", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("ropeway: error: --pdf: ")
    assert (browser.CHROMIUM_ENV in err) and ("not an executable" in err) == bool(browser_env)
    assert not out.exists()
