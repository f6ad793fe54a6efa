"""Render the first page of ``results/report.html`` to ``docs/report_screenshot.png``.

The README's screenshot of the report. It needs PyMuPDF (``pip install -e '.[docs]'``), whose
HTML layout engine renders the self-contained report without a browser::

    .venv/bin/python docs/report_screenshot.py [results/report.html] [docs/report_screenshot.png]
"""

from __future__ import annotations

import sys
from pathlib import Path

import pymupdf

ROOT = Path(__file__).resolve().parents[1]
CSS = ("body{font-family:sans-serif;font-size:9px} table{border-collapse:collapse}"
       " td,th{border:1px solid #bbb;padding:2px;font-size:8px} img{width:420px}")


def main(src: Path, dst: Path, width: float = 800.0, height: float = 1100.0) -> None:
    """Lay the report out on ``width`` × ``height`` pt pages and save page 1 as PNG."""
    story = pymupdf.Story(html=src.read_text(encoding="utf-8"), user_css=CSS)
    box = pymupdf.Rect(0, 0, width, height)
    pdf = dst.with_suffix(".tmp.pdf")
    writer = pymupdf.DocumentWriter(str(pdf))
    dev = writer.begin_page(box)
    story.place(pymupdf.Rect(20, 20, width - 20, height - 20))
    story.draw(dev)
    writer.end_page()
    writer.close()
    with pymupdf.open(str(pdf)) as doc:
        doc[0].get_pixmap(dpi=100).save(str(dst))
    pdf.unlink()


if __name__ == "__main__":
    args = [Path(a) for a in sys.argv[1:]]
    main(args[0] if args else ROOT / "results" / "report.html",
         args[1] if len(args) > 1 else ROOT / "docs" / "report_screenshot.png")
