"""``report.html`` from the report's Markdown (the ``markdown`` package), and its figure grid.

The HTML is the Markdown of :func:`bench.reporting.report.build_markdown` (built with
``html=True``: badges as spans, claim blocks as ``<div class="claim">``, figures as a grid)
converted by Python-Markdown with the extensions ``tables``, ``toc`` (heading ids by
report.py's ``slug``, GitHub's rule, so the contents links of the ``.md`` work in both),
``attr_list`` and ``md_in_html``, in a page with its own style sheet (no script, no external
resource). Figures are *linked*, never embedded: a grid of thumbnails (the PNG scaled by CSS)
each opening the full-size ``figures/fig_*.png`` next to the report, so the page stays small
(the report is always written next to its ``figures/`` folder).
"""

from __future__ import annotations

import html
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import markdown

#: the page's style: readable width, sticky table headers, the verdict badges, the grid
CSS = """
body{font-family:system-ui,-apple-system,"Segoe UI",Roboto,sans-serif;max-width:1280px;
margin:0 auto;padding:1em 2em 4em;line-height:1.45;color:#1f2328;background:#fff}
h1{margin-bottom:.2em}h2{border-bottom:1px solid #d0d7de;padding-bottom:.2em;margin-top:2em}
h3{margin-top:1.6em}h4{margin:.4em 0 .2em}
a{color:#0969da;text-decoration:none}a:hover{text-decoration:underline}
.meta{color:#57606a;font-size:13px;margin:.2em 0 1em}
table{border-collapse:collapse;font-size:13px;margin:.4em 0 1.2em}
th,td{border:1px solid #d0d7de;padding:3px 7px;vertical-align:top;text-align:left}
th{background:#f6f8fa;position:sticky;top:0;z-index:2;box-shadow:0 1px 0 #d0d7de}
tbody tr:nth-child(even) td{background:#fbfcfd}
td:first-child{white-space:nowrap}
.claim td:first-child{white-space:normal;min-width:18em}
.badge{display:inline-block;padding:0 8px;border-radius:10px;font-size:12px;font-weight:600;
color:#fff;white-space:nowrap;line-height:1.6}
.v-reproduced{background:#1a7f37}.v-partly{background:#bf8700}.v-not{background:#cf222e}
.v-none{background:#6e7781}
.ok{color:#1a7f37;font-weight:700}.ko{color:#cf222e;font-weight:700}
.claim{border-left:4px solid #d0d7de;padding:.1em 1em;margin:1em 0;background:#fcfcfd}
.claim p{margin:.3em 0}
blockquote{margin:.3em 0;padding:0 1em;border-left:3px solid #d0d7de;color:#424a53}
code{background:#f6f8fa;padding:0 3px;border-radius:3px;font-size:90%}
.figgrid{display:grid;grid-template-columns:repeat(auto-fill,minmax(280px,1fr));gap:14px;
margin:.6em 0 1.5em}
figure{margin:0;border:1px solid #d0d7de;border-radius:4px;padding:6px;background:#fff}
figure img{width:100%;height:auto;display:block}
figcaption{font-size:12px;color:#424a53;margin-top:4px}
.contents{font-size:14px}.contents ul{margin:.2em 0;padding-left:1.2em}
.contents li{margin:.15em 0}
"""
#: the Python-Markdown extensions the report uses
EXTENSIONS = ("tables", "toc", "attr_list", "md_in_html")


def figure_grid(figs: Sequence[Mapping[str, Any]]) -> list[str]:
    """The raw-HTML figure grid (one block, no blank line inside): per figure a thumbnail
    linking to the full-size PNG (``file``, relative to the report), and its caption."""
    if not figs:
        return []
    out = ['<div class="figgrid">']
    for f in figs:
        src = html.escape(str(f["file"]), quote=True)
        label = f"Fig. {f['number']}" if f.get("number") else ""
        alt = html.escape(label or str(f.get("caption", "")), quote=True)
        head = f"<b>{html.escape(label)}</b> — " if label else ""
        out.append(f'<figure><a href="{src}"><img src="{src}" alt="{alt}" loading="lazy"></a>'
                   f"<figcaption>{head}{html.escape(str(f.get('caption', '')))}</figcaption>"
                   "</figure>")
    return [*out, "</div>", ""]


def to_html(md: str, slugify: Callable[[str], str], title: str = "Reproduction report") -> str:
    """The page: ``md`` converted with :data:`EXTENSIONS`, heading ids by ``slugify``."""
    conv = markdown.Markdown(
        extensions=list(EXTENSIONS),
        extension_configs={"toc": {"slugify": lambda value, _sep: slugify(value)}},
        output_format="html")
    body = conv.convert(md)
    return (f'<!DOCTYPE html>\n<html lang="en"><head><meta charset="utf-8">'
            f'<meta name="viewport" content="width=device-width, initial-scale=1">'
            f"<title>{html.escape(title)}</title><style>{CSS}</style></head>\n"
            f"<body>\n{body}\n</body></html>\n")
