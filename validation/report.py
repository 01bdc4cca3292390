"""Rendering the validation: report.html (self-contained, A4), report.md, metrics.json.

The HTML embeds every figure as a base64 PNG and needs no network; CSS
``@page`` sets A4 with margins so a browser prints it as filed paper, and the
print rules open the folded check tables and keep a figure within one page.
report.pdf (``write(..., pdf=True)``) is that print, made by headless Chromium
(validation.browser). The Markdown file carries the same text and tables and
links the PNG files.
"""

from __future__ import annotations

import base64
import html
import json
import re
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ropeway_spec.results import _jsonable
from validation import browser
from validation.checks import Check
from validation.sections import FigureRef, Section, Table


@dataclass
class ReportMeta:
    """How the report was produced."""

    title: str
    command: str
    created: str
    provenance: dict[str, Any]
    settings: list[tuple[str, str]]
    """(name, value) rows: scenario, hash, quick, cache, workers, wall times, ..."""
    scenario: dict[str, Any] = field(default_factory=dict)
    runs: list[list[str]] = field(default_factory=list)
    """Run table rows: label, cached, wall time, status."""
    validity: list[str] = field(default_factory=list)
    """Results beyond a validity limit (validation.validity), one sentence each; first page."""


def all_checks(sections: list[Section]) -> list[Check]:
    """Every check of every section, in report order."""
    return [c for s in sections for c in s.checks]


def metrics_json(sections: list[Section], meta: ReportMeta) -> dict[str, Any]:
    """The metrics.json content: every compared quantity with its verdict."""
    checks = all_checks(sections)
    return _jsonable(
        {
            "title": meta.title,
            "command": meta.command,
            "created": meta.created,
            "passed": all(c.passed for c in checks),
            "checks_total": len(checks),
            "checks_failed": sum(not c.passed for c in checks),
            "settings": dict(meta.settings),
            **meta.provenance,
            "warnings": [*meta.validity, *(w for s in sections for w in s.warnings)],
            "checks": [c.to_dict() for c in checks],
        }
    )


def write(out_dir: Path, sections: list[Section], meta: ReportMeta, pdf: bool = False) -> None:
    """Write report.html, report.md and metrics.json into ``out_dir``; with ``pdf`` also report.pdf (Chromium)."""
    out_dir.mkdir(parents=True, exist_ok=True)
    (out_dir / "metrics.json").write_text(json.dumps(metrics_json(sections, meta), indent=1, allow_nan=False) + "\n")
    (out_dir / "report.md").write_text(markdown(sections, meta))
    (out_dir / "report.html").write_text(html_report(out_dir, sections, meta))
    if pdf:
        browser.write_pdf(out_dir / "report.html", out_dir / "report.pdf")


# --- formatting -----------------------------------------------------------------


def fmt(value: float) -> str:
    """A number for a table cell."""
    if value != value:  # nan
        return "n/a"
    if value in (float("inf"), float("-inf")):
        return "inf"
    return f"{value:.5g}"


def check_cells(c: Check) -> list[str]:
    """Table cells of one check."""
    if c.measure == "absolute":
        diff, tol = f"{fmt(c.difference)} {c.unit}", f"{fmt(c.tolerance)} {c.unit}"
    else:
        diff, tol = f"{100 * c.difference:.3g} %", f"{100 * c.tolerance:.3g} %"
    return [
        c.section,
        c.name,
        f"{fmt(c.value)} {c.unit}".strip(),
        f"{fmt(c.reference)} {c.unit}".strip(),
        diff,
        tol,
        "pass" if c.passed else "FAIL",
    ]


CHECK_HEADER = ["section", "check", "value", "reference", "difference", "tolerance", "result"]


def _checks_table(checks: list[Check], caption: str) -> Table:
    return Table(caption, CHECK_HEADER, [check_cells(c) for c in checks])


def _failed_table(checks: list[Check]) -> Table | None:
    """The failed checks in full, for the first page (None when all pass)."""
    failed = [c for c in checks if not c.passed]
    if not failed:
        return None
    return Table(
        "Failed checks: value, reference, difference, tolerance and how each was computed.",
        CHECK_HEADER + ["how"],
        [check_cells(c) + [c.how] for c in failed],
    )


def _count_table(sections: list[Section]) -> Table:
    rows = [
        [
            s.title,
            str(len(s.checks)),
            str(sum(c.passed for c in s.checks)),
            str(sum(not c.passed for c in s.checks)),
            str(len(s.warnings)),
        ]
        for s in sections
    ]
    return Table("Checks per section.", ["section", "checks", "passed", "failed", "warnings"], rows)


def _verdict(sections: list[Section]) -> str:
    checks = all_checks(sections)
    failed = sum(not c.passed for c in checks)
    return (
        f"PASS: all {len(checks)} checks within tolerance"
        if not failed
        else f"FAIL: {failed} of {len(checks)} checks outside tolerance"
    )


# --- Markdown -------------------------------------------------------------------


def _md_table(t: Table) -> str:
    cells = [h.replace("|", "\\|") for h in t.header]
    lines = [f"*{t.caption}*", "", "| " + " | ".join(cells) + " |", "|" + "---|" * len(t.header)]
    lines += ["| " + " | ".join(cell.replace("|", "\\|") for cell in row) + " |" for row in t.rows]
    return "\n".join(lines) + "\n"


def markdown(sections: list[Section], meta: ReportMeta) -> str:
    """The report as Markdown (figures linked, not embedded)."""
    out = [f"# {meta.title}", "", f"**{_verdict(sections)}**", ""]
    out += [f"> **VALIDITY WARNING** {w}" for w in meta.validity]
    out += [f"> **WARNING** {w}" for s in sections for w in s.warnings]
    out += [""] + [line for s in sections for f in s.figures if f.key for line in _md_figure(f)]
    out += [_md_table(t) for s in sections for t in s.tables if t.key]
    failed = _failed_table(all_checks(sections))
    out += ["", _md_table(failed)] if failed else []
    out += [
        "",
        "## Summary of checks",
        "",
        _md_table(_count_table(sections)),
        "Every check with its value, reference and tolerance: *All checks*, after the sections.",
        "",
        "## How it was produced",
        "",
        _md_table(Table("Settings and provenance.", ["item", "value"], _produced_rows(meta))),
    ]
    for s in sections:
        out += [f"## {s.title}", "", s.intro, ""]
        out += [f"> **WARNING** {w}" for w in s.warnings] + [""]
        out += [line for f in s.figures for line in _md_figure(f)]
        out += [_md_table(t) for t in s.tables]
        if s.notes:
            out += [s.notes, ""]
    out += ["## All checks", ""]
    out += [_md_table(_checks_table(s.checks, f"Checks of section {s.title}.")) for s in sections if s.checks]
    out += [
        "## Runs",
        "",
        _md_table(
            Table(
                "Every model run (cached runs were reused from an earlier validation).",
                ["run", "key", "cached", "wall time [s]", "status"],
                meta.runs,
            )
        ),
    ]
    return "\n".join(out) + "\n"


def _md_figure(f: FigureRef) -> list[str]:
    data = f" Data: [{f.csv.name}]({f.csv.as_posix()})" if f.csv else ""
    return [f"![{f.caption}]({f.png.as_posix()})", "", f"*{f.caption}*{data}", ""]


def _produced_rows(meta: ReportMeta) -> list[list[str]]:
    rows = [["command", meta.command], ["created", meta.created]]
    rows += [[k, v] for k, v in meta.settings]
    prov = meta.provenance
    rows += [["code version (git)", str(prov.get("code_version", ""))], ["platform", str(prov.get("platform", ""))]]
    rows += [[f"version {k}", v] for k, v in prov.get("versions", {}).items()]
    return rows


# --- HTML -----------------------------------------------------------------------

CSS = """
@page { size: A4; margin: 14mm 12mm 16mm 12mm; }
body { font-family: "DejaVu Sans", Arial, sans-serif; font-size: 10pt; color: #111; max-width: 190mm;
       margin: 0 auto; line-height: 1.35; }
h1 { font-size: 17pt; margin: 0 0 4pt 0; } h2 { font-size: 13pt; margin-top: 16pt; border-bottom: 1px solid #888;
     break-before: page; } h2.first { break-before: auto; } h3 { font-size: 11pt; }
table { border-collapse: collapse; width: 100%; margin: 4pt 0 10pt 0; font-size: 7.5pt; }
th, td { border: 1px solid #bbb; padding: 1.5pt 3pt; text-align: left; vertical-align: top; }
th { background: #eee; } tr { break-inside: avoid; }
details { margin: 3pt 0; } summary { cursor: pointer; font-weight: bold; padding: 2pt 0; }
caption { caption-side: top; text-align: left; font-style: italic; font-size: 8.5pt; padding-bottom: 2pt; }
td.pass { color: #185c18; font-weight: bold; } td.fail { color: #fff; background: #b00020; font-weight: bold; }
.verdict { font-size: 13pt; font-weight: bold; padding: 6pt 8pt; margin: 6pt 0; border-radius: 3pt; }
.verdict.pass { background: #dff3df; color: #185c18; } .verdict.fail { background: #fbe0e4; color: #8a0016; }
.warning { background: #fff3cd; border: 2px solid #e0a800; padding: 5pt 7pt; margin: 5pt 0; font-weight: bold; }
figure { margin: 6pt 0 10pt 0; break-inside: avoid; } figure img { width: 100%; }
figcaption { font-size: 8.5pt; font-style: italic; } code { font-size: 9pt; background: #f3f3f3; }
pre { font-size: 7.5pt; white-space: pre-wrap; background: #f7f7f7; padding: 4pt; }
@media print {
  details::details-content { content-visibility: visible; display: contents; }
  summary { list-style: none; }
  figure img { max-height: 245mm; object-fit: contain; }
}
"""


def _html_table(t: Table, check_cols: bool = False, css_class: str = "") -> str:
    head = "".join(f"<th>{html.escape(h)}</th>" for h in t.header)
    body = []
    for row in t.rows:
        cells = []
        for cell in row:
            verdict = {"pass": ' class="pass"', "FAIL": ' class="fail"'}.get(cell, "")
            cls = verdict if check_cols else ""
            cells.append(f"<td{cls}>{_inline(cell)}</td>")
        body.append("<tr>" + "".join(cells) + "</tr>")
    return (
        f"<table class='{css_class}'><caption>{_inline(t.caption)}</caption><thead><tr>{head}</tr></thead>"
        f"<tbody>{''.join(body)}</tbody></table>"
    )


def _inline(text: str, image: Callable[[str, str], str] | None = None) -> str:
    """Escaped text with **bold**, `code` and (with ``image``) ![alt](path) images."""
    text = html.escape(text, quote=False)
    if image is not None:
        text = IMAGE.sub(lambda m: image(html.unescape(m.group(1)), html.unescape(m.group(2))), text)
    text = re.sub(r"\*\*(.+?)\*\*", r"<strong>\1</strong>", text)
    text = re.sub(r"`(.+?)`", r"<code>\1</code>", text)
    return re.sub(r"(?<![\w*])\*([^*\s][^*]*?)\*(?![\w*])", r"<em>\1</em>", text)


IMAGE = re.compile(r"!\[([^\]]*)\]\(([^)\s]+)\)")


def md_to_html(text: str, image: Callable[[str, str], str] | None = None) -> str:
    """A small Markdown subset: headings, paragraphs, bullet lists, pipe tables, bold, code, images."""
    blocks, out = re.split(r"\n\s*\n", text.strip()), []
    for block in blocks:
        lines = block.strip().splitlines()
        if not lines:
            continue
        if lines[0].startswith("#"):
            level = min(len(lines[0]) - len(lines[0].lstrip("#")) + 2, 4)
            out.append(f"<h{level}>{_inline(lines[0].lstrip('#').strip())}</h{level}>")
            lines = lines[1:]
            if not lines:
                continue
        if all(line.lstrip().startswith(("- ", "* ")) for line in lines):
            out.append("<ul>" + "".join(f"<li>{_inline(line.lstrip()[2:])}</li>" for line in lines) + "</ul>")
        elif all(line.strip().startswith("|") for line in lines) and len(lines) >= 2:
            rows = [[c.strip() for c in line.strip().strip("|").split("|")] for line in lines]
            body = [r for r in rows[1:] if not all(set(c) <= set("-: ") for c in r)]
            out.append(_html_table(Table("", rows[0], body)))
        else:
            out.append(f"<p>{_inline(' '.join(lines), image)}</p>")
    return "\n".join(out)


def _html_figure(out_dir: Path, f: FigureRef) -> str:
    data = f" Data: <code>{html.escape(f.csv.as_posix())}</code>" if f.csv else ""
    return f"<figure>{_img(out_dir, f.png)}<figcaption>{_inline(f.caption)}{data}</figcaption></figure>"


def _img(out_dir: Path, png: Path) -> str:
    path = png if png.is_absolute() else out_dir / png
    data = base64.b64encode(path.read_bytes()).decode()
    return f'<img alt="{html.escape(png.name)}" src="data:image/png;base64,{data}">'


def _embedder(out_dir: Path) -> Callable[[str, str], str]:
    """Markdown image -> embedded figure (a missing file is named, not fatal)."""

    def embed(alt: str, path: str) -> str:
        full = out_dir / path
        if not full.exists():
            return f"[missing figure {html.escape(path)}]"
        return f"<figure>{_img(out_dir, Path(path))}<figcaption>{html.escape(alt)}</figcaption></figure>"

    return embed


def html_report(out_dir: Path, sections: list[Section], meta: ReportMeta) -> str:
    """The self-contained HTML report."""
    verdict = _verdict(sections)
    passed = verdict.startswith("PASS")
    parts = [
        f"<!DOCTYPE html><html lang='en'><head><meta charset='utf-8'><title>{html.escape(meta.title)}</title>"
        f"<style>{CSS}</style></head><body>",
        f"<h1>{html.escape(meta.title)}</h1>",
        f"<div class='verdict {'pass' if passed else 'fail'}'>{html.escape(verdict)}</div>",
    ]
    parts += [f"<div class='warning'>VALIDITY WARNING: {html.escape(w)}</div>" for w in meta.validity]
    parts += [f"<div class='warning'>WARNING: {_inline(w)}</div>" for s in sections for w in s.warnings]
    parts += [_html_figure(out_dir, f) for s in sections for f in s.figures if f.key]
    parts += [_html_table(t) for s in sections for t in s.tables if t.key]
    failed = _failed_table(all_checks(sections))
    parts += [_html_table(failed, True)] if failed else []
    parts += [
        "<h2 class='first'>Summary of checks</h2>",
        _html_table(_count_table(sections)),
        "<p>Every check with its value, reference, tolerance and how it was computed: "
        "<a href='#all-checks'>All checks</a>, after the sections, folded per section.</p>",
        "<h2 class='first'>How it was produced</h2>",
        _html_table(Table("Settings and provenance.", ["item", "value"], _produced_rows(meta))),
    ]
    for s in sections:
        parts += [f"<h2>{html.escape(s.title)}</h2>", md_to_html(s.intro, _embedder(out_dir))]
        parts += [f"<div class='warning'>WARNING: {_inline(w)}</div>" for w in s.warnings]
        parts += [_html_figure(out_dir, f) for f in s.figures]
        parts += [_html_table(t) for t in s.tables]
        if s.notes:
            parts.append(md_to_html(s.notes, _embedder(out_dir)))
    parts.append("<h2 id='all-checks'>All checks</h2>")
    for s in sections:
        if s.checks:
            bad = sum(not c.passed for c in s.checks)
            head = f"{html.escape(s.title)}: {len(s.checks)} checks, {bad} failed"
            table = _html_table(_checks_table(s.checks, f"Checks of section {s.title}."), True)
            parts.append(f"<details{' open' if bad else ''}><summary>{head}</summary>{table}</details>")
    parts += [
        "<h2>Runs</h2>",
        _html_table(
            Table(
                "Every model run (cached runs were reused from an earlier validation).",
                ["run", "key", "cached", "wall time [s]", "status"],
                meta.runs,
            )
        ),
        "<h3>Resolved scenario</h3>",
        f"<pre>{html.escape(json.dumps(meta.scenario, indent=1))}</pre>",
        "</body></html>",
    ]
    return "\n".join(parts)
