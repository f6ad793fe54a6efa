"""The leaderboard as a chapter of the results folder's report (``make bench``, ``bench-mc``).

The suite writes ``report.md`` and ``report.html`` before the leaderboard runs
(``bench/pipeline``), so ``python -m bench leaderboard --report DIR`` adds its chapter to
them afterwards: the Markdown of :func:`bench.leaderboard.page.chapter` one heading level down,
its figure and links relative to the report (e.g. ``leaderboard/scores.png``), between two
marker comments, so a rerun replaces the chapter instead of adding a second one. The HTML
gets the same chapter rendered by the report's own Markdown extensions and filter
(:mod:`bench.reporting.report_html`), before ``</body>``. A suite rerun rewrites the report
without the chapter, until the leaderboard runs again (as ``make bench`` does).
"""

from __future__ import annotations

import os
import re
from pathlib import Path
from typing import Any

from bench.errors import ConfigError

#: the chapter's markers in report.md and report.html
BEGIN, END = "<!-- leaderboard: begin -->", "<!-- leaderboard: end -->"


def report_chapter(res: dict[str, Any], rel: str) -> str:
    """The chapter for a report ``rel`` away from the leaderboard's folder (``##`` level)."""
    from bench.leaderboard.page import chapter

    shown = {**res, "figure": f"{rel}/{res['figure']}" if res.get("figure") else None}
    md = chapter(shown)
    md = re.sub(r"^(#+) ", r"#\1 ", md, flags=re.M)
    return md.replace("# Leaderboard\n", f"# Leaderboard\n\nThe sortable page: [{rel}/index.html]"
                      f"({rel}/index.html) (each cell links to its runs).\n", 1)


def _replace(text: str, block: str, before: str | None) -> str:
    text = re.sub(re.escape(BEGIN) + r".*?" + re.escape(END) + r"\n?", "", text, flags=re.S)
    if before is not None and before in text:
        i = text.rindex(before)
        return text[:i] + block + text[i:]
    return text.rstrip("\n") + "\n\n" + block


def attach(report_dir: str | Path, board_dir: str | Path, res: dict[str, Any]) -> None:
    """Put the chapter into ``report_dir``'s ``report.md`` and ``report.html``.

    Raises:
        ConfigError: the folder holds no report (run ``python -m bench suite`` first).
    """
    import markdown

    from bench.reporting import report_html
    from benchcore.atomic import atomic_write_text

    d = Path(report_dir)
    md_path, html_path = d / "report.md", d / "report.html"
    if not md_path.is_file():
        raise ConfigError(f"--report {d}: no report.md there (python -m bench suite writes it)")
    rel = Path(os.path.relpath(Path(board_dir).resolve(), d.resolve())).as_posix()
    md = report_chapter(res, rel)
    atomic_write_text(md_path, _replace(md_path.read_text(), f"{BEGIN}\n{md}\n{END}\n", None))
    if html_path.is_file():
        body = report_html.sanitize(markdown.markdown(md, extensions=["tables", "toc"]))
        atomic_write_text(html_path, _replace(html_path.read_text(),
                                              f"{BEGIN}\n{body}\n{END}\n", "</body>"))
