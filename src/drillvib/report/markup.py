"""HTML fragments: escaped text, tables, figures, collapsible blocks (no template engine).

Every piece of text that reaches the page goes through :func:`html.escape`
here; the callers pass plain strings and numbers.  Numbers are formatted by
the caller (units and digits are the caller's choice).
"""

from __future__ import annotations

import base64
import html
from collections.abc import Iterable, Sequence

__all__ = ["esc", "table", "section", "details", "png_img", "note", "key_values"]


def esc(text: object) -> str:
    """``text`` as HTML text, quotes escaped too."""
    return html.escape(str(text), quote=True)


def table(header: Sequence[str], rows: Iterable[Sequence[object]], *, css: str = "", flags: Sequence[bool] = ()) -> str:
    """A ``<table>`` of ``rows`` under ``header``; a row whose entry of ``flags`` is true is marked (class ``flag``)."""
    head = "".join(f"<th>{esc(h)}</th>" for h in header)
    body = []
    flags = list(flags)
    for i, row in enumerate(rows):
        cls = ' class="flag"' if i < len(flags) and flags[i] else ""
        body.append(f"<tr{cls}>" + "".join(f"<td>{esc(c)}</td>" for c in row) + "</tr>")
    cls = f' class="{esc(css)}"' if css else ""
    return f"<table{cls}><thead><tr>{head}</tr></thead><tbody>{''.join(body)}</tbody></table>"


def key_values(rows: Iterable[tuple[object, object]]) -> str:
    """A two-column table without a header: name, value."""
    body = "".join(f"<tr><th>{esc(k)}</th><td>{esc(v)}</td></tr>" for k, v in rows)
    return f'<table class="kv"><tbody>{body}</tbody></table>'


def section(anchor: str, title: str, *parts: str) -> str:
    """A ``<section>`` with an ``<h2>`` and the given (already built) HTML parts."""
    return f'<section id="{esc(anchor)}"><h2>{esc(title)}</h2>{"".join(parts)}</section>'


def details(summary: str, body_html: str) -> str:
    """A collapsed block (``<details>``), open on a click."""
    return f"<details><summary>{esc(summary)}</summary>{body_html}</details>"


def note(text: str) -> str:
    """A paragraph of explanatory text."""
    return f'<p class="note">{esc(text)}</p>'


def png_img(png: bytes, alt: str) -> str:
    """An ``<img>`` holding ``png`` inline as a base64 ``data:`` URI (the page needs no other file)."""
    data = base64.b64encode(png).decode("ascii")
    return f'<figure><img class="static" alt="{esc(alt)}" src="data:image/png;base64,{data}"></figure>'
