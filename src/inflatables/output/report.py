"""A self-contained HTML report: text, tables and figures (PNG embedded as data URIs, so
the page works on its own; the PNG and SVG files stay beside it for papers).

A report is a title, a provenance table (version, command, wall time, ...) and a list of
:class:`Section`. Nothing is computed here.
"""

from __future__ import annotations

import base64
import html
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np


@dataclass
class Section:
    title: str
    text: str = ""
    figures: list[tuple[Path, str]] = field(default_factory=list)  # (PNG path, caption)
    tables: list[tuple[str, dict]] = field(default_factory=list)  # (caption, columns)


STYLE = """
body { font-family: sans-serif; max-width: 1200px; margin: 2em auto; color: #222; }
table { border-collapse: collapse; margin: 0.5em 0 1.5em; font-size: 0.85em; }
th, td { border: 1px solid #bbb; padding: 2px 8px; text-align: right; }
th { background: #eee; } td.s { text-align: left; }
figure { margin: 1em 0 2em; } figcaption { font-size: 0.9em; max-width: 1000px; }
img { max-width: 100%; border: 1px solid #ddd; }
"""


def _cell(value) -> str:
    if isinstance(value, float | np.floating):
        text = f"{value:.4g}" if np.isfinite(value) else "-"
        return f"<td>{text}</td>"
    if isinstance(value, int | np.integer):
        return f"<td>{value}</td>"
    return f'<td class="s">{html.escape(str(value))}</td>'


def html_table(columns: dict) -> str:
    names = list(columns)
    n = len(columns[names[0]]) if names else 0
    head = "".join(f"<th>{html.escape(c)}</th>" for c in names)
    body = "".join(
        "<tr>" + "".join(_cell(columns[c][i]) for c in names) + "</tr>" for i in range(n)
    )
    return f"<table><tr>{head}</tr>{body}</table>"


def write_report(path: Path, title: str, provenance: dict, sections: list[Section]) -> None:
    """Write the page to ``path``; figure files are read and embedded."""
    parts = [
        f"<!DOCTYPE html><html><head><meta charset='utf-8'><title>{html.escape(title)}"
        f"</title><style>{STYLE}</style></head><body><h1>{html.escape(title)}</h1>",
        html_table({"": list(provenance), "value": [str(v) for v in provenance.values()]}),
    ]
    for sec in sections:
        parts.append(f"<h2>{html.escape(sec.title)}</h2>")
        if sec.text:
            parts.append(f"<p>{html.escape(sec.text)}</p>")
        for caption, columns in sec.tables:
            parts.append(f"<p><b>{html.escape(caption)}</b></p>{html_table(columns)}")
        for png, caption in sec.figures:
            if png is None:
                continue
            data = base64.b64encode(Path(png).read_bytes()).decode()
            svg = " (and .svg)" if Path(png).with_suffix(".svg").exists() else ""
            parts.append(
                f"<figure><img src='data:image/png;base64,{data}' alt='{html.escape(png.name)}'>"
                f"<figcaption><b>{html.escape(png.name)}</b>{svg}: "
                f"{html.escape(caption)}</figcaption></figure>"
            )
    parts.append("</body></html>")
    Path(path).write_text("\n".join(parts))
