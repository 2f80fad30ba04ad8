"""The report as data: sections of text, tables, figures and animations.

The report is built once as a ``Document`` and then rendered twice, to HTML
(``lt.report.html``) and to PDF (``lt.report.pdf``), so both carry the same content.
Every string here is plain text; the renderers escape it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal, Union

__all__ = [
    "Animation",
    "AxesLabels",
    "Block",
    "Cell",
    "Code",
    "Document",
    "Paragraph",
    "Plot",
    "Section",
    "Table",
    "fmt",
    "num_cell",
    "text_cell",
]


@dataclass(frozen=True)
class Cell:
    """One table cell.

    Parameters
    ----------
    text : str
        What is shown.
    sort : float or str, optional
        The key the HTML table sorts by (default: the text).
    best : bool
        The best value of its column (shown bold, with a marker in the PDF).
    tone : {"", "good", "bad", "warn", "muted"}
        A colour hint, e.g. for a status or a verdict.
    title : str
        A tooltip with more detail (HTML only).
    """

    text: str
    sort: float | str | None = None
    best: bool = False
    tone: Literal["", "good", "bad", "warn", "muted"] = ""
    title: str = ""


@dataclass(frozen=True)
class Table:
    """A table with a title (shown above it); ``rows`` hold ``Cell``s, one per column.

    Every column header that holds numbers names its unit in parentheses, "(-)" for
    a pure number.
    """

    columns: tuple[str, ...]
    rows: tuple[tuple[Cell, ...], ...]
    title: str = ""
    name: str = ""

    def __post_init__(self):
        for k, row in enumerate(self.rows):
            if len(row) != len(self.columns):
                raise ValueError(f"table {self.name!r}: row {k} has {len(row)} cells for {len(self.columns)} columns")


@dataclass(frozen=True)
class Paragraph:
    """Running text; ``kind`` "note" or "warn" sets it apart."""

    text: str
    kind: Literal["p", "note", "warn"] = "p"


@dataclass(frozen=True)
class Code:
    """Preformatted text, e.g. command lines."""

    text: str


@dataclass(frozen=True)
class AxesLabels:
    """The labels of one drawn axes, recorded when its figure is rendered (for checks)."""

    title: str
    xlabel: str
    ylabel: str
    zlabel: str = ""
    has_data: bool = True


@dataclass(frozen=True, eq=False)
class Plot:
    """A figure rendered once to PNG, shown by both renderers.

    Parameters
    ----------
    png : bytes
        The image, drawn at ``dpi``.
    size : (float, float)
        Width and height as drawn, in inches.
    caption, name : str
    axes : tuple of AxesLabels
        One per drawn axes.
    """

    png: bytes
    size: tuple
    caption: str
    name: str
    axes: tuple = ()
    dpi: float = 110.0


@dataclass(frozen=True, eq=False)
class Animation:
    """An animation saved as its own file(s), with a still frame for the PDF.

    ``gif`` is the animated GIF (also inlined in the HTML page); ``still`` a ``Plot``
    of a few frames; ``files`` the paths written (GIF, and MP4 where ffmpeg exists).
    """

    gif: bytes
    still: Plot
    caption: str
    name: str
    files: tuple = ()


Block = Union[Paragraph, Code, Table, Plot, Animation]


@dataclass(frozen=True)
class Section:
    title: str
    anchor: str
    blocks: tuple


@dataclass(frozen=True)
class Document:
    title: str
    subtitle: str
    sections: tuple[Section, ...]


def fmt(value, digits: int = 3, scale: float = 1.0) -> str:
    """A number with ``digits`` significant digits ("n/a" for NaN, "-" for None)."""
    if value is None:
        return "-"
    try:
        v = float(value) * scale
    except (TypeError, ValueError):
        return str(value)
    if math.isnan(v):
        return "n/a"
    if math.isinf(v):
        return "inf" if v > 0 else "-inf"
    if v != 0 and (abs(v) < 10 ** -(digits + 1) or abs(v) >= 10 ** (digits + 3)):
        return f"{v:.{max(digits - 1, 0)}e}"
    return f"{v:.{digits}g}" if abs(v) < 10**digits else f"{v:.0f}"


def num_cell(value, digits: int = 3, scale: float = 1.0, best: bool = False, tone="") -> Cell:
    """A numeric cell that sorts by its value (NaN sorts last)."""
    try:
        v = float(value) * scale
    except (TypeError, ValueError):
        v = math.nan
    return Cell(fmt(value, digits, scale), sort=(v if math.isfinite(v) else math.inf), best=best, tone=tone)


def text_cell(value, tone="", title: str = "") -> Cell:
    return Cell("" if value is None else str(value), tone=tone, title=title)
