"""Building the hub's pages: server-rendered HTML, everything shown from files escaped.

``Html`` marks text that is already HTML (made here); anything else put into a page goes through ``escape``.
Cards are Markdown rendered by markdown-it (CommonMark with tables) with raw HTML off, so a card's ``<script>`` is shown
as text; their YAML front matter is split off and shown as a table. No page links or loads anything outside the
service: every ``src`` and ``href`` is a path on it (``tests/api/test_pages.py`` checks).
"""

from __future__ import annotations

from collections.abc import Iterable
from html import escape as _escape

__all__ = ["Html", "escape", "page", "table", "code_block", "card_html", "front_matter", "link", "size_text"]

STYLE = """
body { font-family: system-ui, sans-serif; margin: 0; color: #1d2327; background: #fafbfc; }
header { background: #1d2327; padding: 0.6rem 1.5rem; }
header a { color: #fff; margin-right: 1.2rem; text-decoration: none; font-weight: 600; }
main { max-width: 72rem; margin: 1.5rem auto; padding: 0 1.5rem; }
table { border-collapse: collapse; margin: 0.8rem 0; font-size: 0.92rem; }
th, td { border: 1px solid #d5dbe0; padding: 0.3rem 0.6rem; text-align: left; vertical-align: top; }
th { background: #eef1f4; }
pre { background: #eef1f4; padding: 0.7rem; overflow-x: auto; position: relative; }
pre button { position: absolute; top: 0.3rem; right: 0.3rem; }
.card { background: #fff; border: 1px solid #d5dbe0; padding: 0.2rem 1.2rem; margin: 1rem 0; }
.licence { font-weight: 600; color: #8a4b00; }
form { background: #fff; border: 1px solid #d5dbe0; padding: 0.8rem 1.2rem; margin: 1rem 0; }
textarea { width: 100%; font-family: monospace; }
.result { white-space: pre-wrap; font-family: monospace; font-size: 0.85rem; }
"""


class Html(str):
    """Text that is HTML already (built by these functions): not escaped again."""


def escape(value: object) -> Html:
    return value if isinstance(value, Html) else Html(_escape(str(value), quote=True))


def link(href: str, text: object) -> Html:
    """``<a>`` to a path of this service (``href`` made here, its text escaped)."""
    return Html(f'<a href="{escape(href)}">{escape(text)}</a>')


def page(title: str, *parts: Html, script: bool = False) -> str:
    """A whole page: the header's links, the title, the parts; ``script``: the page's small local script."""
    nav = "".join(
        link(h, t) for h, t in (("/", "motionhub"), ("/reports", "reports"), ("/try", "try it"), ("/docs", "API"))
    )
    js = '<script src="/static/motionhub.js" defer></script>' if script else ""
    return (
        f'<!doctype html><html lang="en"><head><meta charset="utf-8"><title>{escape(title)} - motionhub</title>'
        f'<meta name="viewport" content="width=device-width, initial-scale=1"><style>{STYLE}</style>{js}</head>'
        f"<body><header>{nav}</header><main><h1>{escape(title)}</h1>{''.join(parts)}</main></body></html>"
    )


def table(headers: Iterable[str], rows: Iterable[Iterable[object]]) -> Html:
    head = "".join(f"<th>{escape(h)}</th>" for h in headers)
    body = "".join("<tr>" + "".join(f"<td>{escape(c)}</td>" for c in row) + "</tr>" for row in rows)
    return Html(f"<table><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>")


def code_block(text: str) -> Html:
    """A block of code to copy (the page's script adds a copy button where it runs)."""
    return Html(f'<pre class="copy"><code>{escape(text)}</code></pre>')


def front_matter(card: str) -> tuple[dict[str, str], str]:
    """A card's YAML front matter (its top-level ``key: value`` lines; lists joined) and the Markdown after it."""
    if not card.startswith("---\n"):
        return {}, card
    end = card.find("\n---", 4)
    if end < 0:
        return {}, card
    fields: dict[str, str] = {}
    key = None
    for line in card[4:end].splitlines():
        if line.startswith("- ") and key:
            fields[key] = ", ".join(filter(None, (fields[key], line[2:].strip())))
        elif ":" in line and not line.startswith(" "):
            key, value = line.split(":", 1)
            fields[key.strip()] = value.strip()
    return fields, card[end + 4 :].lstrip("\n")


def card_html(card: str) -> Html:
    """A model or dataset card as HTML: its front matter as a table, its Markdown rendered, raw HTML shown as text."""
    from markdown_it import MarkdownIt

    fields, text = front_matter(card)
    rendered = MarkdownIt("commonmark", {"html": False}).enable("table").render(text)
    meta = table(("field", "value"), fields.items()) if fields else Html("")
    return Html(f'<div class="card">{meta}{rendered}</div>')


def size_text(size: int) -> str:
    for unit, scale in (("GB", 1 << 30), ("MB", 1 << 20), ("kB", 1 << 10)):
        if size >= scale:
            return f"{size / scale:.1f} {unit}"
    return f"{size} B"
