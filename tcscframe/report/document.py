"""The report's document model: ``report.md`` and ``report.html`` from one list of blocks.

The run's writer (:func:`tcscframe.run.outputs.write_outputs`) builds the report from the
finished record. The report is built once as a list of blocks (heading, paragraph, table, figure, code) and
rendered twice, to Markdown and to self-contained HTML (figures inlined as base64 PNG), so the
two never disagree.
"""

from __future__ import annotations

import base64
import html
import re
from pathlib import Path

import numpy as np



# -------------------------------------------------------------------------------- blocks ----
class Report:
    def __init__(self, title: str):
        self.title = title
        self.blocks: list[tuple] = []

    def heading(self, text, level=2):
        self.blocks.append(("heading", level, text))

    def paragraph(self, text):
        self.blocks.append(("paragraph", text))

    def table(self, header, rows, empty: str | None = None):
        """A table; without rows none at all (a header alone tells nothing), or the
        paragraph ``empty`` when the absence is worth saying."""
        rows = [list(r) for r in rows]
        if rows:
            self.blocks.append(("table", list(header), rows))
        elif empty:
            self.paragraph(empty)

    def figure(self, path: Path, caption: str):
        if path is not None and Path(path).exists():
            self.blocks.append(("figure", Path(path), caption))

    def code(self, text, wrap: bool = False):
        """A preformatted block: ``wrap`` for a long formula (it wraps in HTML), else a
        matrix whose columns must stay aligned (it scrolls in its own box)."""
        self.blocks.append(("code", text, wrap))

    def markdown(self) -> str:
        out = [f"# {self.title}", ""]
        for block in self.blocks:
            kind = block[0]
            if kind == "heading":
                out += ["#" * block[1] + " " + block[2], ""]
            elif kind == "paragraph":
                out += [block[1], ""]
            elif kind == "table":
                out.append("| " + " | ".join(_cell(h) for h in block[1]) + " |")
                out.append("|" + "---|" * len(block[1]))
                out += ["| " + " | ".join(_cell(c) for c in row) + " |" for row in block[2]]
                out.append("")
            elif kind == "figure":
                out += [f"![{block[2]}]({block[1].name})", "", f"*{block[2]}*", ""]
            elif kind == "code":
                out += ["```", block[1], "```", ""]
        return "\n".join(out)

    def html(self) -> str:
        out = ["<!DOCTYPE html><html><head><meta charset='utf-8'>",
               "<meta name='viewport' content='width=device-width, initial-scale=1'>",
               f"<title>{html.escape(self.title)}</title><style>{STYLE}</style></head><body>",
               f"<h1>{inline_html(self.title)}</h1>"]
        for block in self.blocks:
            kind = block[0]
            if kind == "heading":
                out.append(f"<h{block[1]}>{inline_html(block[2])}</h{block[1]}>")
            elif kind == "paragraph":
                css = " class='warn'" if block[1].startswith("**WARNING") else ""
                out.append(f"<p{css}>{inline_html(block[1])}</p>")
            elif kind == "table":
                out.append("<div class='table'><table><tr>"
                           + "".join(f"<th>{inline_html(h)}</th>" for h in block[1]) + "</tr>")
                out += ["<tr>" + "".join(f"<td>{inline_html(str(c))}</td>" for c in row)
                        + "</tr>" for row in block[2]]
                out.append("</table></div>")
            elif kind == "figure":
                data = base64.b64encode(block[1].read_bytes()).decode("ascii")
                out.append(f"<figure><img src='data:image/png;base64,{data}' "
                           f"alt='{html.escape(block[2])}'><figcaption>"
                           f"{inline_html(block[2])}</figcaption></figure>")
            elif kind == "code":
                css = " class='wrap'" if block[2] else ""
                out.append(f"<pre{css}>{html.escape(block[1])}</pre>")
        out.append("</body></html>")
        return "\n".join(out)


#: The report's page style: long formulas wrap, wide tables scroll inside their own box, so
#: that nothing runs off the page.
STYLE = ("body{font-family:sans-serif;max-width:1100px;margin:auto;padding:0 1em}"
         "div.table{overflow-x:auto;margin:0.6em 0}table{border-collapse:collapse}"
         "td,th{border:1px solid #bbb;padding:2px 6px;font-size:90%;vertical-align:top}"
         "img{max-width:100%;height:auto}figure{margin:1em 0}"
         "pre{overflow-x:auto;background:#f6f6f6;padding:6px}"
         "pre.wrap{white-space:pre-wrap;overflow-wrap:anywhere}"
         "p,td{overflow-wrap:anywhere}code{background:#f2f2f2;padding:0 2px}"
         ".warn{color:#b00}")

_CODE = re.compile(r"`([^`]+)`")
_STRONG = re.compile(r"\*\*(.+?)\*\*")


def inline_html(text: str) -> str:
    """The inline Markdown the report writes (`` `code` `` and ``**strong**``) as HTML, the
    rest escaped."""
    parts = _CODE.split(str(text))
    out = []
    for k, part in enumerate(parts):
        if k % 2:
            out.append(f"<code>{html.escape(part)}</code>")
        else:
            out.append(_STRONG.sub(r"<strong>\1</strong>", html.escape(part)))
    return "".join(out)


def _cell(value) -> str:
    """A Markdown table cell: ``|`` escaped (``max |deviation|``), one line."""
    return str(value).replace("|", "\\|").replace("\n", " ")


# -------------------------------------------------------------------------- formatting ----
def fmt(value, digits=4):
    if value is None:
        return "-"
    if isinstance(value, (bool, np.bool_)):
        return "yes" if value else "NO"
    if isinstance(value, (int, np.integer)):
        return str(value)
    try:
        value = float(value)
    except (TypeError, ValueError):
        return str(value)
    if not np.isfinite(value):
        return "-"
    text = f"{value:.{digits}g}"
    return "0" if text == "-0" else text  # a value that rounds to zero has no sign


#: The smallest window of the eigenvalue maps: the electromechanical band (as the paper's Figs. 5
#: and 7); fast exciter and TCSC poles (-100 1/s) would otherwise squash it. It grows to show
#: every electromechanical mode (:func:`tcscframe.report.figures.map_window`).
MAP_RANGES = {"real_range": (-1.5, 0.3), "imag_range": (0.0, 10.0)}

#: The damping ratio drawn on the eigenvalue maps of a run without a specification (an
#: open-loop study): the usual 5 % target, for orientation only.
REFERENCE_DAMPING_RATIO = 0.05
