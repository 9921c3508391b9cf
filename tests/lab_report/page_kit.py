"""Reading a report page back for the tests: its elements' attributes, the verdict rows of
its banner and its tables' cells (html.parser, no browser)."""

from __future__ import annotations

import base64
from html.parser import HTMLParser


class PageParser(HTMLParser):
    """Every start tag with its attributes; the banner's rows (``tr`` with ``data-check``)
    as (run, check, result); each table's rows of cell texts (``titled``: the data tables
    by their caption)."""

    def __init__(self):
        super().__init__()
        self.tags: list[tuple[str, dict]] = []
        self.checks: list[tuple[str, str, str]] = []
        self.tables: list[list[list[str]]] = []
        self.titled: dict[str, list[list[str]]] = {}  # data tables by their caption
        self._caption: list[str] | None = None
        self._last_caption = ""
        self._row: list[str] | None = None
        self._cell: list[str] | None = None
        self._check: tuple[str, str] | None = None

    def handle_starttag(self, tag, attrs):
        attributes = dict(attrs)
        self.tags.append((tag, attributes))
        if tag == "table":
            self.tables.append([])
            if attributes.get("class") == "data":
                self.titled[self._last_caption] = self.tables[-1]
        elif tag == "figcaption":
            self._caption = []
        elif tag == "tr":
            self._row = []
            self._check = ((attributes["data-run"], attributes["data-check"])
                           if "data-check" in attributes else None)
        elif tag in ("td", "th"):
            self._cell = []

    def handle_data(self, data):
        if self._cell is not None:
            self._cell.append(data)
        if self._caption is not None:
            self._caption.append(data)

    def handle_endtag(self, tag):
        if tag == "figcaption" and self._caption is not None:
            self._last_caption, self._caption = "".join(self._caption).strip(), None
        elif tag in ("td", "th") and self._cell is not None and self._row is not None:
            self._row.append("".join(self._cell).strip())
            self._cell = None
        elif tag == "tr" and self._row is not None:
            if self.tables:
                self.tables[-1].append(self._row)
            if self._check is not None:
                self.checks.append((*self._check, self._row[2]))
            self._row, self._check = None, None


def parse_page(html: str) -> PageParser:
    """The parsed page."""
    parser = PageParser()
    parser.feed(html)
    parser.close()
    return parser


def image_bytes(data_uri: str) -> tuple[str, bytes]:
    """The media type and decoded bytes of a base64 ``data:`` URI."""
    head, _, payload = data_uri.partition(",")
    assert head.startswith("data:") and head.endswith(";base64"), head[:60]
    return head[5:-7], base64.b64decode(payload, validate=True)
