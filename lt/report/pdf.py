"""The report as a PDF, written directly: text in the PDF core fonts, rules, and the figures' PNGs.

A4 landscape pages laid out top-down by a cursor. Text is set in the PDF core fonts
(Helvetica, Courier: nothing embedded) and wrapped by its width from those fonts'
metrics (the AFM files matplotlib ships), so table headers and cells never run into
each other. Each section starts on a new page; within a section, text, tables and
figures flow one after another. A figure is the PNG both renderers share, embedded as
it is: it is placed on the current page if it fits, shrunk a little when that keeps the
page from ending nearly empty, and otherwise starts the next page. A table's title,
header and first rows stay together, and its header repeats on every page it spans. No
page is less than a quarter full except the last one of a section; ``render_pdf``
returns each page's fill so that this can be checked.
"""

from __future__ import annotations

import functools
import io
import logging
import struct
import zlib
from dataclasses import dataclass

from matplotlib import _afm, font_manager
from matplotlib.font_manager import FontProperties
from PIL import Image

from lt.io import atomic_open
from lt.report.document import Animation, Code, Document, Paragraph, Plot, Table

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


class _PdfFile:
    """A PDF 1.4 file written object by object to a binary stream.

    It knows four things: the four PDF core fonts (Helvetica and Courier, regular and
    bold, in WinAnsiEncoding: nothing embedded), pages whose content stream draws text,
    lines and images, images embedded as the PNG's own compressed data (an 8-bit RGB
    PNG's IDAT stream is a valid FlateDecode stream with PNG predictors, so nothing is
    decoded or compressed again), and the document information.
    """

    FONTS = {("normal", "sans-serif"): "F1", ("bold", "sans-serif"): "F2",
             ("normal", "monospace"): "F3", ("bold", "monospace"): "F4"}
    _BASE = {"F1": "Helvetica", "F2": "Helvetica-Bold", "F3": "Courier", "F4": "Courier-Bold"}

    def __init__(self, fh, info: dict):
        self.fh, self.offsets, self.kids = fh, {}, []
        self._next = 4 + len(self._BASE)      # 1 catalog, 2 page tree, 3 info, 4-7 the fonts
        self.fh.write(b"%PDF-1.4\n%\xe2\xe3\xcf\xd3\n")
        self._info = info

    def _new(self) -> int:
        self._next += 1
        return self._next - 1

    def _object(self, num: int, body: bytes, stream: bytes | None = None) -> None:
        self.offsets[num] = self.fh.tell()
        self.fh.write(f"{num} 0 obj\n".encode() + body)
        if stream is not None:
            self.fh.write(b"\nstream\n" + stream + b"\nendstream")
        self.fh.write(b"\nendobj\n")

    def image(self, png: bytes) -> int:
        """Write a PNG as an image XObject; returns its object number."""
        width, height, data = _png_rgb(png)
        num = self._new()
        self._object(num, (f"<< /Type /XObject /Subtype /Image /Width {width} /Height {height} /ColorSpace "
                           f"/DeviceRGB /BitsPerComponent 8 /Filter /FlateDecode /DecodeParms << /Predictor 15 "
                           f"/Colors 3 /BitsPerComponent 8 /Columns {width} >> /Length {len(data)} >>").encode(),
                     data)
        return num

    def page(self, content: bytes, images: dict) -> None:
        """Add a page with a content stream and the image XObjects it names."""
        data = zlib.compress(content, 6)
        stream = self._new()
        self._object(stream, f"<< /Filter /FlateDecode /Length {len(data)} >>".encode(), data)
        fonts = " ".join(f"/{name} {4 + k} 0 R" for k, name in enumerate(self._BASE))
        xobjects = " ".join(f"/{name} {num} 0 R" for name, num in images.items())
        num = self._new()
        self._object(num, (f"<< /Type /Page /Parent 2 0 R /MediaBox [0 0 {_W * 72:.2f} {_H * 72:.2f}] /Resources "
                           f"<< /Font << {fonts} >> /XObject << {xobjects} >> >> /Contents {stream} 0 R >>").encode())
        self.kids.append(num)

    def close(self) -> None:
        for k, name in enumerate(self._BASE):
            self._object(4 + k, f"<< /Type /Font /Subtype /Type1 /BaseFont /{self._BASE[name]} "
                                "/Encoding /WinAnsiEncoding >>".encode())
        self._object(2, f"<< /Type /Pages /Kids [{' '.join(f'{k} 0 R' for k in self.kids)}] "
                        f"/Count {len(self.kids)} >>".encode())
        self._object(1, b"<< /Type /Catalog /Pages 2 0 R >>")
        self._object(3, ("<< " + " ".join(f"/{k} {_pdf_string(v).decode('latin-1')}" for k, v in self._info.items())
                         + " >>").encode("latin-1"))
        xref = self.fh.tell()
        size = self._next
        rows = [b"0000000000 65535 f \n"] + [f"{self.offsets[n]:010d} 00000 n \n".encode() for n in range(1, size)]
        self.fh.write(f"xref\n0 {size}\n".encode() + b"".join(rows)
                      + f"trailer\n<< /Size {size} /Root 1 0 R /Info 3 0 R >>\nstartxref\n{xref}\n%%EOF\n".encode())


def _pdf_string(text: str) -> bytes:
    """A PDF literal string in WinAnsiEncoding (a character outside it becomes ?)."""
    raw = str(text).encode("cp1252", errors="replace")
    return b"(" + raw.replace(b"\\", b"\\\\").replace(b"(", b"\\(").replace(b")", b"\\)").replace(b"\r", b"") + b")"


def _png_rgb(png: bytes) -> tuple[int, int, bytes]:
    """(width, height, compressed rows) of a PNG as 8-bit RGB with PNG predictors.

    An 8-bit RGB, non-interlaced PNG gives its IDAT data as it is; any other PNG is
    converted (transparency over white) and encoded once more.
    """
    if png[:8] == b"\x89PNG\r\n\x1a\n":
        pos, header, idat = 8, None, []
        while pos + 8 <= len(png):
            length = int.from_bytes(png[pos:pos + 4], "big")
            kind, body = png[pos + 4:pos + 8], png[pos + 8:pos + 8 + length]
            pos += 12 + length
            if kind == b"IHDR":
                header = struct.unpack(">IIBBBBB", body)
            elif kind == b"IDAT":
                idat.append(body)
            elif kind == b"IEND":
                break
        if header is not None and header[2:5] == (8, 2, 0) and header[6] == 0 and idat:
            return header[0], header[1], b"".join(idat)
    with Image.open(io.BytesIO(png)) as im:
        rgba = im.convert("RGBA")
    flat = Image.new("RGB", rgba.size, "white")
    flat.paste(rgba, mask=rgba.getchannel("A"))
    buf = io.BytesIO()
    flat.save(buf, format="PNG")
    return _png_rgb(buf.getvalue())


def _rgb(color: str) -> str:
    """ "#rrggbb" as PDF colour operands."""
    value = color.lstrip("#")
    return " ".join(f"{int(value[k:k + 2], 16) / 255:.3f}" for k in (0, 2, 4))


_ASCENT = {"sans-serif": 0.718, "monospace": 0.629}   # the core fonts' ascenders (em)


class _Canvas:
    """One page's content stream, in inches from the bottom-left corner."""

    def __init__(self, pdf: _PdfFile):
        self.pdf, self.ops, self.images = pdf, [], {}

    def text(self, x: float, y: float, lines, size: float, step: float | None = None, weight: str = "normal",
             family: str = "sans-serif", color: str = "#222222", top: bool = True) -> None:
        """Lines of text from (x, y): y is the top of the first line, or its baseline when not ``top``."""
        font = _PdfFile.FONTS[("bold" if weight == "bold" else "normal", family)]
        base = (y - _ASCENT.get(family, 0.718) * size / 72 if top else y) * 72
        ops = [f"BT /{font} {size:g} Tf {_rgb(color)} rg {x * 72:.2f} {base:.2f} Td "
               f"{(step if step is not None else size * 1.2 / 72) * 72:.3f} TL".encode()]
        for k, line in enumerate(lines):
            ops.append((b" T* " if k else b" ") + _pdf_string(line) + b" Tj")
        self.ops.append(b"".join(ops) + b" ET")

    def line(self, x0: float, y0: float, x1: float, y1: float, color: str, width: float) -> None:
        self.ops.append(f"q {width:g} w {_rgb(color)} RG {x0 * 72:.2f} {y0 * 72:.2f} m {x1 * 72:.2f} "
                        f"{y1 * 72:.2f} l S Q".encode())

    def image(self, png: bytes, x: float, y: float, width: float, height: float) -> None:
        """A PNG stretched over the rectangle with lower-left corner (x, y)."""
        name = f"Im{len(self.images) + 1}"
        self.images[name] = self.pdf.image(png)
        self.ops.append(f"q {width * 72:.3f} 0 0 {height * 72:.3f} {x * 72:.3f} {y * 72:.3f} cm /{name} Do Q".encode())

    def finish(self) -> None:
        self.pdf.page(b"\n".join(self.ops), self.images)


class _Pages:
    """A cursor over pages: writes top-down, starts a page when the next block is too tall."""

    def __init__(self, pdf: _PdfFile, title: str):
        self.pdf, self.title = pdf, title
        self.page, self.y = None, 0.0
        self.section = ""
        self.pages: list[PageInfo] = []

    # ---------------------------------------------------------------- pages
    def _new(self):
        self.flush()
        self.page = _Canvas(self.pdf)
        self.page.text(_MARGIN, 0.3, [f"{self.title}  -  {self.section}  -  page {len(self.pages) + 1}"], 7,
                      color="#888888", top=False)
        self.y = _H - _MARGIN

    def flush(self, last_of_section: bool = False):
        if self.page is not None:
            fill = (_H - _MARGIN - self.y) / _USABLE_H
            self.pages.append(PageInfo(len(self.pages) + 1, self.section, min(max(fill, 0.0), 1.0), last_of_section))
            self.page.finish()
            self.page = None

    @property
    def room(self) -> float:
        return self.y - _BOTTOM if self.page is not None else 0.0

    @property
    def fill(self) -> float:
        return (_H - _MARGIN - self.y) / _USABLE_H if self.page is not None else 1.0

    def need(self, height: float):
        if self.page is None or self.room < height:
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
            # The lines that fit on this page, as one text block; the rest start the next.
            self.need(step)
            y, n = self.y, 0
            while n < len(lines) and y - _BOTTOM >= step:
                y -= step
                n += 1
            self._lines(_MARGIN + indent, lines[:n], size, step, weight=weight, family=family, color=color)
            self.y, lines = y, lines[n:]
        self.y -= step * 0.45

    def _lines(self, x: float, lines: list, size: float, step: float, **kw):
        """Several lines as one text block (one font and colour setting for all of them)."""
        lines = [line for line in lines]
        while lines and not lines[-1]:
            lines.pop()
        if lines:
            self.page.text(x, self.y, lines, size, step, **kw)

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
            self.page.text(_MARGIN, self.y, [line], 8.0, weight="bold", color="#333333")
            self.y -= 8.0 * 1.35 / 72
        self.y -= 0.05

        def header():
            for j, c in enumerate(head):
                self._lines(xs[j], c, size, step, weight="bold")
            self.y -= head_h - 0.06
            self.page.line(xs[0], self.y + 0.01, xs[-1] - gap, self.y + 0.01, "#999999", 0.6)
            self.y -= 0.06

        # The rows on a page are written column by column, a run of cells of one style
        # as one multi-line text block: row k starts at its line offset, so the columns
        # stay aligned, and a page gets a few dozen blocks instead of thousands.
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
            if self.page is not None and (fit >= 0.7 or (self.fill < _MIN_FILL and fit > 0.3)):
                scale *= fit
                height = h_in * scale
            else:
                self._new()
        width = w_in * scale
        self.page.image(plot.png, _MARGIN + (usable - width) / 2, self.y - height, width, height)
        self.y -= height + 0.05
        for line in cap_lines:
            self.page.text(_MARGIN, self.y, [line], 8.0, color="#444444")
            self.y -= 8.0 * 1.35 / 72
        self.y -= 0.15


def render_pdf(doc: Document, path) -> list[PageInfo]:
    """Write the document to ``path`` atomically; returns one ``PageInfo`` per page."""
    n_fig = n_tab = 0
    with atomic_open(path) as fh:
        pdf = _PdfFile(fh, {"Title": doc.title, "Creator": "lt-report"})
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
        pdf.close()
    return pages.pages
