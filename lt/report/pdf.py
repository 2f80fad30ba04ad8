"""The report as a PDF drawn with matplotlib alone (``PdfPages``, the PDF backend).

A4 landscape pages laid out top-down by a cursor. Text is set in the PDF core fonts
(Helvetica, Courier: nothing embedded, and an order of magnitude faster to write than
embedded TrueType) and wrapped by its width from those fonts' metrics, so table headers
and cells never run into each other. Each section starts on a new page; within a section, text, tables and
figures flow one after another. A figure is the PNG both renderers share: it is
placed on the current page if it fits, shrunk a little when that keeps the page from
ending nearly empty, and otherwise starts the next page. A table's title, header and
first rows stay together, and its header repeats on every page it spans. No page is
less than a quarter full except the last one of a section; ``render_pdf`` returns
each page's fill so that this can be checked.
"""

from __future__ import annotations

import functools
import io
import logging
from dataclasses import dataclass

import matplotlib
import numpy as np
from matplotlib import _afm, font_manager
from matplotlib.backends.backend_pdf import PdfPages
from matplotlib.font_manager import FontProperties
from matplotlib.lines import Line2D
from PIL import Image

from lt.io import atomic_open
from lt.report.document import Animation, Code, Document, Paragraph, Plot, Table
from lt.report.figures import new_figure

__all__ = ["PageInfo", "column_layout", "measure", "render_pdf", "wrap_measured"]

_W, _H = 11.69, 8.27          # A4 landscape, in
_MARGIN = 0.5                 # in
_BOTTOM = 0.7                 # lowest text line, in (the footer sits below)
_USABLE_H = _H - _MARGIN - _BOTTOM
_TONES = {"bad": "#a11d1d", "good": "#17692b", "warn": "#8a5a00", "muted": "#888888", "": "#222222"}
_PARA = {"warn": "#8a5a00", "note": "#2c4a7a", "p": "#222222"}
_MIN_FILL = 0.25              # no page emptier than this, except a section's last


@dataclass(frozen=True)
class PageInfo:
    """One PDF page: its section, how much of its height holds content, and whether it
    is the last page of its section."""

    number: int
    section: str
    fill: float
    last_of_section: bool


_CORE = {"sans-serif": "Helvetica", "monospace": "Courier"}
_LP = 0.936   # Helvetica's ascender + descender (em): matplotlib's line pitch per unit linespacing
_RC = {"pdf.use14corefonts": True, "font.family": "sans-serif", "font.sans-serif": ["Helvetica"],
       "font.monospace": ["Courier"]}


@functools.lru_cache(maxsize=8)
def _advances(weight: str, family: str) -> tuple[dict, float]:
    """Character advances of a PDF core font (1/1000 em) and the default for others."""
    prop = FontProperties(family=_CORE.get(family, "Helvetica"), weight=weight)
    quiet = logging.getLogger("matplotlib.font_manager")
    level = quiet.level
    quiet.setLevel(logging.ERROR)
    try:
        path = font_manager.findfont(prop, fontext="afm")
    finally:
        quiet.setLevel(level)
    with open(path, "rb") as fh:
        afm = _afm.AFM(fh)
    widths = {}
    for code in range(32, 256):
        try:
            widths[chr(code)] = float(afm.get_width_char(code))
        except KeyError:
            continue
    return widths, 600.0 if family == "monospace" else 1000.0


@functools.lru_cache(maxsize=65536)
def measure(text: str, size: float, weight: str = "normal", family: str = "sans-serif") -> float:
    """The width of one line of text in the report's PDF font, in inches (its AFM metrics)."""
    if not text:
        return 0.0
    widths, default = _advances("bold" if weight == "bold" else "normal", family)
    return sum(widths.get(ch, default) for ch in text) * size / 1000.0 / 72.0


def wrap_measured(text: str, width: float, size: float, weight: str = "normal",
                  family: str = "sans-serif") -> list[str]:
    """Lines of ``text`` no wider than ``width`` inches (words longer than that are split)."""
    lines: list[str] = []
    for para in str(text).splitlines() or [""]:
        current = ""
        for word in para.split(" "):
            trial = word if not current else f"{current} {word}"
            if measure(trial, size, weight, family) <= width:
                current = trial
                continue
            if current:
                lines.append(current)
            while measure(word, size, weight, family) > width and len(word) > 1:
                cut = max(1, int(len(word) * width / measure(word, size, weight, family)))
                while cut > 1 and measure(word[:cut], size, weight, family) > width:
                    cut -= 1
                lines.append(word[:cut])
                word = word[cut:]
            current = word
        lines.append(current)
    return lines


_GAP = 0.08  # in, between table columns


def column_layout(table: Table, usable: float) -> tuple[float, list[float], float]:
    """(font size in pt, column widths in in, gap in in) of a table ``usable`` inches wide.

    The font shrinks (down to 5.5 pt) until every header's longest word fits; then the
    columns that can wrap are narrowed, the widest first, never below their longest
    header word. Every cell is later wrapped to its column's width, so no text crosses
    into the next column.
    """
    ncol = len(table.columns)
    size = 7.5

    def cell_text(cell):
        return cell.text + (" *" if cell.best else "")

    while True:
        natural = [max([measure(table.columns[j], size, "bold")]
                       + [measure(cell_text(r[j]), size, "bold" if r[j].best else "normal") for r in table.rows])
                   for j in range(ncol)]
        least = [max(measure(w, size, "bold") for w in (c.split() or [c])) for c in table.columns]
        if sum(least) + _GAP * ncol <= usable or size <= 5.5:
            break
        size -= 0.5
    widths = [min(n, max(usable * 0.45, le)) for n, le in zip(natural, least)]
    while sum(widths) + _GAP * ncol > usable:
        j = max(range(ncol), key=lambda i: widths[i] - least[i])
        if widths[j] - least[j] <= 1e-3:
            break
        excess = sum(widths) + _GAP * ncol - usable
        widths[j] = max(least[j], widths[j] - max(excess / 4, 0.02))
    return size, widths, _GAP


class _Pages:
    """A cursor over pages: writes top-down, starts a page when the next block is too tall."""

    def __init__(self, pdf: PdfPages, title: str):
        self.pdf, self.title = pdf, title
        self.fig, self.y = None, 0.0
        self.section = ""
        self.pages: list[PageInfo] = []

    # ---------------------------------------------------------------- pages
    def _new(self):
        self.flush()
        self.fig = new_figure(_W, _H)
        self.fig.set_layout_engine("none")
        self.fig.text(_MARGIN / _W, 0.3 / _H, f"{self.title}  -  {self.section}  -  page {len(self.pages) + 1}",
                      fontsize=7, color="#888888")
        self.y = _H - _MARGIN

    def flush(self, last_of_section: bool = False):
        if self.fig is not None:
            fill = (_H - _MARGIN - self.y) / _USABLE_H
            self.pages.append(PageInfo(len(self.pages) + 1, self.section, min(max(fill, 0.0), 1.0), last_of_section))
            self.pdf.savefig(self.fig)
            self.fig = None

    @property
    def room(self) -> float:
        return self.y - _BOTTOM if self.fig is not None else 0.0

    @property
    def fill(self) -> float:
        return (_H - _MARGIN - self.y) / _USABLE_H if self.fig is not None else 1.0

    def need(self, height: float):
        if self.fig is None or self.room < height:
            self._new()

    def start_section(self, title: str, first: bool):
        if not first:
            self.flush(last_of_section=True)
        self.section = title
        self.need(1.5)

    # ---------------------------------------------------------------- text
    def text(self, text: str, size: float = 9.0, weight="normal", family="sans-serif", color="#222222",
             indent: float = 0.0):
        lines = wrap_measured(text, _W - 2 * _MARGIN - indent, size, weight, family)
        step = size * 1.35 / 72
        while lines:
            # The lines that fit on this page, as one text artist; the rest start the next.
            self.need(step)
            y, n = self.y, 0
            while n < len(lines) and y - _BOTTOM >= step:
                y -= step
                n += 1
            self._lines(_MARGIN + indent, lines[:n], size, step, weight=weight, family=family, color=color)
            self.y, lines = y, lines[n:]
        self.y -= step * 0.45

    def _lines(self, x: float, lines: list, size: float, step: float, **kw):
        """Several lines as one text artist (far cheaper to write than one per line)."""
        lines = [line for line in lines]
        while lines and not lines[-1]:
            lines.pop()
        if lines:
            self.fig.text(x / _W, self.y / _H, "\n".join(lines), fontsize=size, va="top", ha="left",
                          linespacing=step * 72 / size / _LP, **kw)

    # ---------------------------------------------------------------- tables
    def table(self, table: Table, number: int):
        usable = _W - 2 * _MARGIN
        size, widths, gap = column_layout(table, usable)
        xs = [_MARGIN]
        for w in widths:
            xs.append(xs[-1] + w + gap)

        def cell_text(cell):
            return cell.text + (" *" if cell.best else "")

        step = size * 1.42 / 72

        def wrap(text, j, weight="normal"):
            return wrap_measured(text, widths[j] + 1e-6, size, weight) or [""]

        head = [wrap(c, j, "bold") for j, c in enumerate(table.columns)]
        head_h = max(len(c) for c in head) * step + 0.06
        body = [[wrap(cell_text(c), j, "bold" if c.best else "normal") for j, c in enumerate(row)]
                for row in table.rows]
        row_h = [max(len(c) for c in cells) * step for cells in body]
        title_lines = wrap_measured(f"Table {number}. {table.title}" if table.title else f"Table {number}.",
                                    usable, 8.0, "bold")
        title_h = len(title_lines) * 8.0 * 1.35 / 72 + 0.05
        keep = title_h + head_h + min(sum(row_h[:3]), _USABLE_H / 3)
        if self.room < keep:
            self._new()
        for line in title_lines:
            self.fig.text(_MARGIN / _W, self.y / _H, line, fontsize=8.0, va="top", weight="bold", color="#333333")
            self.y -= 8.0 * 1.35 / 72
        self.y -= 0.05

        def header():
            for j, c in enumerate(head):
                self._lines(xs[j], c, size, step, weight="bold")
            self.y -= head_h - 0.06
            self.fig.add_artist(Line2D([xs[0] / _W, (xs[-1] - gap) / _W], [(self.y + 0.01) / _H] * 2,
                                       transform=self.fig.transFigure, color="#999999", lw=0.6))
            self.y -= 0.06

        # The rows on a page are written column by column, a run of cells of one style
        # as one multi-line text artist: row k starts at its line offset, so the columns
        # stay aligned, and the PDF gets a few dozen artists per page instead of thousands.
        pending: list[list] = [[] for _ in range(len(widths))]
        state = {"top": 0.0, "offset": 0}

        def flush_rows():
            for j, entries in enumerate(pending):
                k = 0
                while k < len(entries):
                    style = entries[k][2]
                    start, lines, cursor = entries[k][0], [], entries[k][0]
                    while k < len(entries) and entries[k][2] == style:
                        offset, chunk, _ = entries[k]
                        lines += [""] * (offset - cursor) + chunk
                        cursor = offset + len(chunk)
                        k += 1
                    y, self.y = self.y, state["top"] - start * step
                    self._lines(xs[j], lines, size, step, weight=style[0], color=style[1])
                    self.y = y
                entries.clear()

        def new_page():
            flush_rows()
            self._new()
            header()
            state.update(top=self.y, offset=0)

        header()
        state.update(top=self.y, offset=0)
        for cells, row in zip(body, table.rows):
            first = 0
            n_lines = max(len(c) for c in cells)
            while first < n_lines:
                # A row taller than the room left is split between pages, line by line.
                fit = int((self.room - 0.02) // step)
                if fit < min(n_lines - first, 2):
                    new_page()
                    continue
                last = min(n_lines, first + fit)
                for j, (c, cell) in enumerate(zip(cells, row)):
                    chunk = c[first:last]
                    if any(chunk):
                        style = ("bold" if cell.best else "normal", _TONES.get(cell.tone, "#222222"))
                        pending[j].append((state["offset"], chunk, style))
                state["offset"] += last - first
                self.y -= (last - first) * step
                first = last
        flush_rows()
        self.y -= 0.15

    # ---------------------------------------------------------------- figures
    def image(self, plot: Plot, caption: str):
        usable = _W - 2 * _MARGIN
        w_in, h_in = plot.size
        scale = min(1.0, usable / w_in, (_USABLE_H - 0.6) / h_in)
        cap_lines = wrap_measured(caption, usable, 8.0)
        cap_h = len(cap_lines) * 8.0 * 1.35 / 72 + 0.1
        height = h_in * scale
        if self.room < height + cap_h:
            # Shrink onto this page when that keeps the page from ending nearly empty
            # (or costs little); otherwise the figure starts the next page.
            fit = (self.room - cap_h) / height if height > 0 else 0.0
            if self.fig is not None and (fit >= 0.7 or (self.fill < _MIN_FILL and fit > 0.3)):
                scale *= fit
                height = h_in * scale
            else:
                self._new()
        width = w_in * scale
        with Image.open(io.BytesIO(plot.png)) as im:
            pixels = np.asarray(im.convert("RGB"))
        x0 = _MARGIN + (usable - width) / 2
        ax = self.fig.add_axes([x0 / _W, (self.y - height) / _H, width / _W, height / _H])
        ax.imshow(pixels, interpolation="none", aspect="auto")
        ax.set_axis_off()
        self.y -= height + 0.05
        for line in cap_lines:
            self.fig.text(_MARGIN / _W, self.y / _H, line, fontsize=8.0, va="top", color="#444444")
            self.y -= 8.0 * 1.35 / 72
        self.y -= 0.15


def render_pdf(doc: Document, path) -> list[PageInfo]:
    """Write the document to ``path`` atomically; returns one ``PageInfo`` per page."""
    n_fig = n_tab = 0
    quiet = logging.getLogger("matplotlib.font_manager")
    level = quiet.level
    quiet.setLevel(logging.ERROR)
    try:
        with matplotlib.rc_context(_RC):
            return _render(doc, path)
    finally:
        quiet.setLevel(level)


def _render(doc: Document, path) -> list[PageInfo]:
    n_fig = n_tab = 0
    with atomic_open(path) as fh:
        with PdfPages(fh, metadata={"Title": doc.title, "Creator": "lt-report"}) as pdf:
            pages = _Pages(pdf, doc.title)
            pages.section = doc.sections[0].title if doc.sections else ""
            pages.need(1.0)
            pages.text(doc.title, size=17, weight="bold")
            pages.text(doc.subtitle, size=9.5, color="#555555")
            for k, section in enumerate(doc.sections):
                pages.start_section(section.title, first=(k == 0))
                pages.y -= 0.05
                pages.text(f"{k + 1}. {section.title}", size=13, weight="bold")
                for block in section.blocks:
                    if isinstance(block, Paragraph):
                        pages.text(block.text, size=9, color=_PARA.get(block.kind, "#222222"))
                    elif isinstance(block, Code):
                        pages.text(block.text, size=7.5, family="monospace", indent=0.15)
                    elif isinstance(block, Table):
                        n_tab += 1
                        pages.table(block, n_tab)
                    elif isinstance(block, Plot):
                        n_fig += 1
                        pages.image(block, f"Figure {n_fig}. {block.caption}")
                    elif isinstance(block, Animation):
                        n_fig += 1
                        files = ", ".join(str(f) for f in block.files) or "not saved"
                        pages.image(block.still, f"Figure {n_fig} (frames of the animation; files: {files}). "
                                                 f"{block.caption}")
            pages.flush(last_of_section=True)
    return pages.pages

