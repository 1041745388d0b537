"""Render a report :class:`~.blocks.Document` as one self-contained HTML page.

Figures are embedded as base64 PNG (``data:`` URIs), so the page can be mailed
or archived alone; a figure file that is missing is named in its place.
"""

from __future__ import annotations

import base64
import html
import re
from pathlib import Path

from .blocks import Bullets, Code, Document, Figure, Heading, Para, Table

_CSS = """
body{font-family:system-ui,sans-serif;max-width:1100px;margin:2em auto;padding:0 1em;
color:#222;line-height:1.45}
table{border-collapse:collapse;margin:.5em 0 1.2em;font-size:.9em}
th,td{border:1px solid #bbb;padding:.25em .5em;text-align:right}
th{background:#eee} td:first-child,th:first-child{text-align:left}
caption{caption-side:bottom;font-style:italic;font-size:.85em;padding-top:.3em;text-align:left}
.fail{background:#fdd}.pass{background:#dfd}.na{background:#f3f3f3}
img{max-width:100%;border:1px solid #ddd} figure{margin:1em 0}
figcaption{font-style:italic;font-size:.85em}
pre{background:#f6f6f6;padding:.6em;overflow-x:auto;white-space:pre-wrap}
code{background:#f3f3f3;padding:0 .2em}
"""

_VERDICT_CLASS = {"pass": "pass", "holds": "pass", "ok": "pass", "FAIL": "fail",
                  "fails": "fail", "failed": "fail", "missing": "fail", "n/a": "na"}


def inline(text: str) -> str:
    """Escape, then ``**bold**`` and ```code``` spans."""
    s = html.escape(str(text))
    s = re.sub(r"`([^`]+)`", r"<code>\1</code>", s)
    return re.sub(r"\*\*([^*]+)\*\*", r"<strong>\1</strong>", s)


def _cell(text: str, tag: str = "td") -> str:
    cls = _VERDICT_CLASS.get(str(text).split(" ")[0]) if tag == "td" else None
    attr = f' class="{cls}"' if cls else ""
    return f"<{tag}{attr}>{inline(text)}</{tag}>"


def _image(base: Path, fig: Figure) -> str:
    p = base / fig.path
    try:
        data = base64.b64encode(p.read_bytes()).decode("ascii")
    except OSError:
        return f"<p><em>figure {html.escape(str(fig.path))} is missing</em></p>"
    cap = f"<figcaption>{inline(fig.caption)}</figcaption>" if fig.caption else ""
    return (f'<figure><img alt="{html.escape(fig.caption)}" '
            f'src="data:image/png;base64,{data}">{cap}</figure>')


def render_html(doc: Document, base: Path) -> str:
    """The page; ``base`` is the folder the figure paths are relative to."""
    parts = ["<!DOCTYPE html>", '<html lang="en"><head><meta charset="utf-8">',
             f"<title>{html.escape(doc.title)}</title><style>{_CSS}</style></head><body>",
             f"<h1>{inline(doc.title)}</h1>"]
    for b in doc.blocks:
        if isinstance(b, Heading):
            n = min(max(b.level, 2), 6)
            parts.append(f"<h{n}>{inline(b.text)}</h{n}>")
        elif isinstance(b, Para):
            parts.append(f"<p>{inline(b.text)}</p>")
        elif isinstance(b, Bullets):
            parts.append("<ul>" + "".join(f"<li>{inline(i)}</li>" for i in b.items) + "</ul>")
        elif isinstance(b, Table):
            cap = f"<caption>{inline(b.caption)}</caption>" if b.caption else ""
            head = "<tr>" + "".join(_cell(h, "th") for h in b.headers) + "</tr>"
            rows = "".join("<tr>" + "".join(_cell(c) for c in r) + "</tr>" for r in b.rows)
            parts.append(f"<table>{cap}<thead>{head}</thead><tbody>{rows}</tbody></table>")
        elif isinstance(b, Figure):
            parts.append(_image(base, b))
        elif isinstance(b, Code):
            parts.append(f"<pre>{html.escape(b.text)}</pre>")
    parts.append("</body></html>")
    return "\n".join(parts) + "\n"
