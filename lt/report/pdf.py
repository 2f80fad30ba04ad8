"""The report as a PDF drawn with matplotlib alone (``PdfPages``, the PDF backend).

Text and tables are laid out on A4 landscape pages with ``Figure.text``; figures are
saved as vector pages with their caption below; an animation becomes its strip of
frames. No system packages are needed.
"""

from __future__ import annotations

import textwrap

from matplotlib.backends.backend_pdf import PdfPages

from lt.io import atomic_open
from lt.report.document import Animation, Code, Document, Paragraph, Plot, Table
from lt.report.figures import new_figure

__all__ = ["render_pdf"]

_W, _H = 11.69, 8.27          # A4 landscape, in
_MARGIN = 0.5                 # in
_CHAR = 0.62                  # average glyph width over the font size (DejaVu Sans)
_TONES = {"bad": "#a11d1d", "good": "#17692b", "warn": "#8a5a00", "muted": "#888888", "": "#222222"}


class _Pages:
    """A cursor over text pages: writes lines top-down and starts a page when full."""

    def __init__(self, pdf: PdfPages, title: str):
        self.pdf, self.title = pdf, title
        self.fig, self.y, self.page = None, 0.0, 0

    def _new(self):
        self.flush()
        self.fig = new_figure(_W, _H)
        self.fig.set_layout_engine("none")
        self.page += 1
        self.fig.text(_MARGIN / _W, 0.3 / _H, f"{self.title}  -  page {self.pdf.get_pagecount() + 1}", fontsize=7,
                      color="#888888")
        self.y = _H - _MARGIN

    def flush(self):
        if self.fig is not None:
            self.pdf.savefig(self.fig)
            self.fig = None

    def need(self, height: float):
        if self.fig is None or self.y - height < _MARGIN + 0.2:
            self._new()

    def line(self, x: float, text: str, size: float, **kw):
        self.fig.text(x / _W, self.y / _H, text, fontsize=size, va="top", ha="left", **kw)

    def text(self, text: str, size: float = 9.0, weight="normal", family="sans-serif", color="#222222",
             indent: float = 0.0):
        width = int((_W - 2 * _MARGIN - indent) * 72 / (size * (0.62 if family == "monospace" else 0.58)))
        lines = []
        for para in str(text).splitlines() or [""]:
            lines += textwrap.wrap(para, width=width, break_long_words=True, replace_whitespace=False) or [""]
        step = size * 1.35 / 72
        for line in lines:
            self.need(step)
            self.line(_MARGIN + indent, line, size, weight=weight, family=family, color=color)
            self.y -= step
        self.y -= step * 0.4

    def table(self, table: Table):
        ncol = len(table.columns)
        natural = [max([len(table.columns[j]) * 0.6] + [len(r[j].text) + (2 if r[j].best else 0) for r in table.rows])
                   for j in range(ncol)]
        # A header word never breaks: its longest word is the column's least width.
        words = [max(len(w) for w in (c.split() or [c])) for c in table.columns]
        widths = [int(max(min(w, 90), 4, words[j])) for j, w in enumerate(natural)]
        usable = _W - 2 * _MARGIN
        size = 7.5
        while size > 5.5 and sum(widths) + ncol > usable * 72 / (_CHAR * size):
            size -= 0.5
        avail = int(usable * 72 / (_CHAR * size)) - ncol
        # Too wide even at the smallest font: narrow the widest columns first (they wrap).
        while sum(widths) > avail and max(w - m for w, m in zip(widths, words)) > 0 and max(widths) > 6:
            j = max(range(ncol), key=lambda i: widths[i] if widths[i] > words[i] else -1)
            widths[j] -= 1
        char = _CHAR * size / 72
        xs = [_MARGIN]
        for w in widths:
            xs.append(xs[-1] + (w + 1) * char)
        step = size * 1.3 / 72

        def wrap(text, w):
            return textwrap.wrap(text, width=w, break_long_words=True) or [""]

        def header():
            cells = [wrap(c, widths[j]) for j, c in enumerate(table.columns)]
            n = max(len(c) for c in cells)
            self.need(n * step + step)
            for j, c in enumerate(cells):
                for k, t in enumerate(c):
                    self.fig.text(xs[j] / _W, (self.y - k * step) / _H, t, fontsize=size, va="top", weight="bold")
            self.y -= n * step
            self.fig.add_artist(_rule(self.fig, self.y + 0.02, xs[0], xs[-1]))
            self.y -= 0.04

        header()
        for row in table.rows:
            cells = [wrap(c.text + (" *" if c.best else ""), widths[j]) for j, c in enumerate(row)]
            n = max(len(c) for c in cells)
            if self.y - n * step < _MARGIN + 0.2:
                self._new()
                header()
            for j, (c, cell) in enumerate(zip(cells, row)):
                for k, t in enumerate(c):
                    self.fig.text(xs[j] / _W, (self.y - k * step) / _H, t, fontsize=size, va="top",
                                  weight="bold" if cell.best else "normal", color=_TONES.get(cell.tone, "#222222"))
            self.y -= n * step + 0.02
        if table.caption:
            self.text(table.caption, size=7.5, color="#555555")
        self.y -= 0.1


def _rule(fig, y, x0, x1):
    from matplotlib.lines import Line2D

    return Line2D([x0 / _W, x1 / _W], [y / _H, y / _H], transform=fig.transFigure, color="#999999", lw=0.6)


def _figure_page(pdf: PdfPages, fig, caption: str):
    # The caption goes below the figure as its x super-label, which the constrained
    # layout makes room for.
    fig.supxlabel("\n".join(textwrap.wrap(caption, width=int(fig.get_figwidth() * 72 / 4.6))), fontsize=8,
                  ha="center")
    pdf.savefig(fig)


def render_pdf(doc: Document, path) -> int:
    """Write the document to ``path`` atomically; returns the number of pages.

    Note: figure pages get their caption added as a super x-label, so render the HTML
    first if both are made from the same document.
    """
    with atomic_open(path) as fh:
        with PdfPages(fh, metadata={"Title": doc.title, "Creator": "lt-report"}) as pdf:
            pages = _Pages(pdf, doc.title)
            pages.need(1.0)
            pages.text(doc.title, size=18, weight="bold")
            pages.text(doc.subtitle, size=10, color="#555555")
            pages.text("Contents: " + "; ".join(f"{k + 1}. {s.title}" for k, s in enumerate(doc.sections)), size=9)
            n_fig = 0
            for k, section in enumerate(doc.sections):
                pages.need(1.2)
                pages.y -= 0.1
                pages.text(f"{k + 1}. {section.title}", size=13, weight="bold")
                for block in section.blocks:
                    if isinstance(block, Paragraph):
                        color = {"warn": "#8a5a00", "note": "#2c4a7a"}.get(block.kind, "#222222")
                        pages.text(block.text, size=9, color=color)
                    elif isinstance(block, Code):
                        pages.text(block.text, size=7.5, family="monospace", indent=0.15)
                    elif isinstance(block, Table):
                        pages.table(block)
                    elif isinstance(block, (Plot, Animation)):
                        n_fig += 1
                        kind = "" if isinstance(block, Plot) else " (frames of the animation)"
                        pages.flush()
                        fig = block.figure if isinstance(block, Plot) else block.strip
                        _figure_page(pdf, fig, f"Figure {n_fig}{kind}. {block.caption}")
            pages.flush()
            count = pdf.get_pagecount()
    return count
