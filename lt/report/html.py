"""The report as one self-contained HTML page.

Images are inlined as base64 data URIs (the PNG figures the PDF also shows, the GIF
animations); there are no external scripts, styles or fonts. Tables are real ``<table>``s, sortable by clicking a
header (a small inline script). Every string from the document passes ``html.escape``.
"""

from __future__ import annotations

import base64
import math
from html import escape

from lt.report.document import Animation, Code, Document, Paragraph, Plot, Table

__all__ = ["render_html"]

_CSS = """
body{font-family:-apple-system,"Segoe UI",Helvetica,Arial,sans-serif;margin:0 auto;max-width:1250px;padding:1em 2em;
color:#222;line-height:1.45}
h1{font-size:1.7em;margin-bottom:.1em}h2{border-bottom:2px solid #ccc;padding-bottom:.2em;margin-top:2em}
.subtitle{color:#555;margin-top:0}
nav ol{columns:2;font-size:.95em}
table{border-collapse:collapse;margin:.6em 0 1.4em;font-size:.82em}
th,td{border:1px solid #ccc;padding:.25em .45em;text-align:left;vertical-align:top}
th{background:#eef1f5;cursor:pointer;user-select:none;position:sticky;top:0}
th.sorted-asc::after{content:" \\25B2"}th.sorted-desc::after{content:" \\25BC"}
td.best{font-weight:bold;background:#e6f4e6}td.best::after{content:" *"}
td.good{color:#17692b}td.bad{color:#a11d1d;font-weight:bold}td.warn{color:#8a5a00}td.muted{color:#888}
caption{caption-side:top;text-align:left;color:#333;font-weight:bold;font-size:1.02em;padding-bottom:.3em}
figure{margin:1em 0 2em}figure img{max-width:100%;border:1px solid #ddd}
figcaption{color:#444;font-size:.92em}
pre{background:#f6f8fa;border:1px solid #ddd;padding:.6em;overflow-x:auto;font-size:.85em;white-space:pre-wrap}
p.note{background:#f3f6fb;border-left:4px solid #6c8ebf;padding:.4em .7em}
p.warn{background:#fdf5e6;border-left:4px solid #d08b00;padding:.4em .7em}
"""

# Sorts a table by the clicked column: numbers by data-sort, text otherwise.
_SCRIPT = """
(function(){
  function key(td){var s=td.getAttribute('data-sort');var v=(s===null)?td.textContent:s;
    var n=parseFloat(v);return isNaN(n)?{n:false,v:v.toLowerCase()}:{n:true,v:n};}
  document.querySelectorAll('table.sortable').forEach(function(table){
    var heads=table.querySelectorAll('thead th');
    heads.forEach(function(th,col){
      th.addEventListener('click',function(){
        var asc=!th.classList.contains('sorted-asc');
        heads.forEach(function(h){h.classList.remove('sorted-asc','sorted-desc');});
        th.classList.add(asc?'sorted-asc':'sorted-desc');
        var body=table.tBodies[0];var rows=Array.prototype.slice.call(body.rows);
        rows.sort(function(a,b){var x=key(a.cells[col]),y=key(b.cells[col]);
          var c=(x.n&&y.n)?(x.v-y.v):String(x.v).localeCompare(String(y.v));return asc?c:-c;});
        rows.forEach(function(r){body.appendChild(r);});
      });
    });
  });
})();
"""


def _sort_attr(sort) -> str:
    if sort is None:
        return ""
    if isinstance(sort, float):
        if math.isnan(sort) or math.isinf(sort):
            sort = 1e308 if (math.isnan(sort) or sort > 0) else -1e308
        return f' data-sort="{sort!r}"'
    return f' data-sort="{escape(str(sort))}"'


def _table(table: Table, number: int) -> str:
    out = [f'<table class="sortable" id="{escape(table.name)}">',
           f"<caption>Table {number}. {escape(table.title)}</caption>"]
    out.append("<thead><tr>" + "".join(f"<th>{escape(c)}</th>" for c in table.columns) + "</tr></thead><tbody>")
    for row in table.rows:
        cells = []
        for cell in row:
            classes = " ".join(c for c in ("best" if cell.best else "", cell.tone) if c)
            attrs = (f' class="{classes}"' if classes else "") + _sort_attr(cell.sort)
            attrs += f' title="{escape(cell.title)}"' if cell.title else ""
            cells.append(f"<td{attrs}>{escape(cell.text)}</td>")
        out.append("<tr>" + "".join(cells) + "</tr>")
    out.append("</tbody></table>")
    return "\n".join(out)


def _img(data: bytes, mime: str, alt: str, width: int | None = None) -> str:
    size = f' width="{width}"' if width else ""
    return f'<img src="data:{mime};base64,{base64.b64encode(data).decode("ascii")}"{size} alt="{escape(alt)}">'


def render_html(doc: Document) -> str:
    """The document as one HTML page (str)."""
    parts = ["<!DOCTYPE html>", '<html lang="en"><head><meta charset="utf-8">',
             f"<title>{escape(doc.title)}</title>", f"<style>{_CSS}</style></head><body>",
             f"<h1>{escape(doc.title)}</h1>", f'<p class="subtitle">{escape(doc.subtitle)}</p>',
             "<nav><h2>Contents</h2><ol>"]
    parts += [f'<li><a href="#{escape(s.anchor)}">{escape(s.title)}</a></li>' for s in doc.sections]
    parts.append("</ol></nav>")
    n_fig = n_tab = 0
    for section in doc.sections:
        parts.append(f'<section id="{escape(section.anchor)}"><h2>{escape(section.title)}</h2>')
        for block in section.blocks:
            if isinstance(block, Paragraph):
                cls = f' class="{block.kind}"' if block.kind != "p" else ""
                parts.append(f"<p{cls}>{escape(block.text)}</p>")
            elif isinstance(block, Code):
                parts.append(f"<pre>{escape(block.text)}</pre>")
            elif isinstance(block, Table):
                n_tab += 1
                parts.append(_table(block, n_tab))
            elif isinstance(block, Plot):
                n_fig += 1
                width = int(round(block.size[0] * block.dpi))
                parts.append(f'<figure id="fig-{escape(block.name)}">' + _img(block.png, "image/png", block.caption, width)
                             + f"<figcaption>Figure {n_fig}. {escape(block.caption)}</figcaption></figure>")
            elif isinstance(block, Animation):
                n_fig += 1
                files = ", ".join(str(f) for f in block.files) or "not saved"
                parts.append(f'<figure id="anim-{escape(block.name)}">' + _img(block.gif, "image/gif", block.caption)
                             + f"<figcaption>Figure {n_fig} (animated; saved as {escape(files)}). "
                               f"{escape(block.caption)}</figcaption></figure>")
        parts.append("</section>")
    parts.append(f"<script>{_SCRIPT}</script></body></html>")
    return "\n".join(parts)
