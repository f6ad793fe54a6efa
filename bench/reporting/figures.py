"""The report's figures, rebuilt from stored runs (numbers and captions of the seed).

The catalogue (``bench/data/figures.toml``) declares every figure: its number, the source's
caption, the quantity it plots and the runs it compares (by default from the scenario or sweep
that lists the number in ``bench/experiments/scenarios.py``). Runs are named by their
:class:`~bench.experiments.runid.RunId`, built from the declarations
(:meth:`~bench.experiments.scenarios.Scenario.run_id`,
:meth:`~bench.experiments.scenarios.Sweep.run_id`); a figure's explicit ``runs`` are tables
``{controller = ..., study = ..., point = [[key, value], ...]}`` on the figure's scenario, or,
in the older form, the text of a run id, read back into its RunId (and refused unless it is
the canonical text of that RunId). :func:`figure_specs` keeps the figures whose runs are
present; a scenario's own figures (those comparing the report pair, Kelly and Slotine-Li) also
draw the scenario's runs of controllers from outside the package (a user's class run with
``suite --controller FILE.py:CLASS``, an installed plugin's), so that such a law appears in
the figures as in the tables; :func:`make_figures` renders them, with the names, styles, units and titles of
:mod:`bench.reporting.style` (``docs/figures.md``) and an entry's ``note`` printed under its
figure (Figs. T.1-T.2: why two of their curves coincide).

The arms chapter's figures (``A.*``, ours: no source has an arm) compare Kelly and Slotine-Li
per PUMA 560 scenario: the six joint errors (``joint_errors``, one panel per joint), the
end-effector position error (``ee_error``: MuJoCo forward kinematics of the run's plant at the
recorded ``qpos`` and at the desired ``q``, at about 300 samples) and the base-parameter
estimates (``theta_relerr_summary``: the largest and the median relative error over the
parameters; 40 thin lines per controller would be unreadable). A run that diverged is drawn
up to its divergence, marked in the legend.
"""

from __future__ import annotations

import json
import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from bench.errors import AdaptiveBenchError
from bench.experiments.runid import RunId
from bench.experiments.scenarios import SCENARIOS, SWEEPS, get_scenario
from bench.progress import progress
from bench.reporting.plots import (
    Line,
    desired_xy_figure,
    feedback_diagram,
    plot_ee_error,
    plot_joint_errors,
    plot_quantity,
    plot_theta_relerr_summary,
    save_figure,
)
from bench.reporting.style import (
    SWEEP_STYLES,
    TITLE_SIZE,
    add_note,
    display_name,
    figure_title,
    param_label,
    param_symbol,
    themed,
    title_chars,
)
from bench.reporting.text import inline_math
from bench.results.npz import load_run
from bench.robots.base import REPORT_PAIR

FIGURES_FILE = Path(__file__).resolve().parents[1] / "data" / "figures.toml"
#: quantities drawn without runs of their own (3.2-3.5: from the source's first run, or none)
STATIC = ("desired:0", "desired:1", "desired_xy", "diagram")
#: quantities of several panels (the arms chapter's A.* figures), titled above all panels
MULTI_PANEL = {"joint_errors": plot_joint_errors, "theta_relerr_summary": plot_theta_relerr_summary}


@dataclass(frozen=True)
class CatalogueEntry:
    """One figure of the catalogue.

    Attributes:
        number: e.g. ``"3.6"``, ``"B.21"``, ``"T.1"``.
        caption: the source's caption (ours for the T.* figures).
        quantity: see the head of ``figures.toml``.
        source: scenario or sweep name.
        chapter: the report section: the entry's ``chapter``, else the chapter its source
            declares (Tar's own figures, numbered ``T.*``, are in ``"tar"``).
        compare: ``"controllers"``, ``"values"`` or ``"runs"``.
        at: the sweep value of a ``"controllers"`` comparison on a sweep.
        runs: explicit runs (``compare = "runs"``).
        note: a note drawn under the figure (e.g. why two curves coincide), or ``""``.
    """

    number: str
    caption: str
    quantity: str
    source: str
    chapter: str
    compare: str
    at: Any = None
    runs: tuple[RunId, ...] = ()
    note: str = ""

    @property
    def scenario(self) -> str:
        """The scenario behind the figure (a sweep's base scenario)."""
        return SWEEPS[self.source].scenario if self.source in SWEEPS else self.source


#: our own figures (Tar's chapter has none) are numbered ``T.*`` and belong to Tar's chapter
OWN_FIGURES, OWN_CHAPTER = "T.", "tar"


def _declared_chapter(source: str) -> str:
    return SWEEPS[source].chapter if source in SWEEPS else get_scenario(source).chapter


def parse_run_id(text: str) -> RunId:
    """The :class:`RunId` whose text is ``text`` (the inverse of ``str(RunId)``: names never
    contain ``__``, a point is ``key=<JSON value>``).

    Raises:
        ValueError: ``text`` is not the canonical text of a RunId.
    """
    parts = text.split("__")
    if len(parts) < 2:
        raise ValueError(f"{text!r} is not a run id (scenario__controller or "
                         "study__scenario__[key=value__...]controller)")
    if len(parts) == 2:
        rid = RunId(parts[0], parts[1])
    else:
        point = []
        for item in parts[2:-1]:
            key, eq, value = item.partition("=")
            if not eq:
                raise ValueError(f"{text!r}: {item!r} is not key=value")
            point.append((key, json.loads(value)))
        rid = RunId(parts[1], parts[-1], parts[0], tuple(point))
    if str(rid) != text:
        raise ValueError(f"{text!r} is not the canonical text of a run id (that is {rid})")
    return rid


def _explicit_run(n: str, scenario: str, item: Any) -> RunId:
    """One entry of a figure's ``runs``: a table on the figure's scenario, or a run id's text."""
    if isinstance(item, dict):
        return RunId(item.get("scenario", scenario), item["controller"], item.get("study", ""),
                     tuple((k, v) for k, v in item.get("point", [])))
    try:
        return parse_run_id(str(item))
    except (ValueError, AdaptiveBenchError) as exc:
        raise ValueError(f"Fig. {n}: {exc}") from None


def catalogue(path: Path = FIGURES_FILE) -> list[CatalogueEntry]:
    """Every figure of the report, in report order (checked against the registries)."""
    with path.open("rb") as fh:
        raw = tomllib.load(fh)["figure"]
    declared: dict[str, str] = {}
    for name, figs in [(s.name, s.figures) for s in SCENARIOS.values()] + [
            (s.name, s.figures) for s in SWEEPS.values()]:
        for n in figs:
            if n in declared:
                raise ValueError(f"Fig. {n} is declared by both {declared[n]} and {name}")
            declared[n] = name
    out: list[CatalogueEntry] = []
    for f in raw:
        n = f["number"]
        src = f.get("source") or declared.get(n)
        if f.get("optional") and src not in SCENARIOS and src not in SWEEPS:
            continue  # a figure of an optional robot that is not installed
        if src is None or (src not in SCENARIOS and src not in SWEEPS):
            raise ValueError(f"Fig. {n}: no scenario or sweep '{src}'")
        if n in declared and declared[n] != src:
            raise ValueError(f"Fig. {n}: source {src}, but {declared[n]} declares it")
        sw = SWEEPS.get(src)
        default = "values" if sw is not None and len(sw.values) > 1 else "controllers"
        compare = "runs" if "runs" in f else f.get("compare", default)
        sc = sw.scenario if sw is not None else src
        chapter = f.get("chapter") or (OWN_CHAPTER if n.startswith(OWN_FIGURES)
                                       else _declared_chapter(src))
        runs = tuple(_explicit_run(n, sc, r) for r in f.get("runs", ()))
        out.append(CatalogueEntry(n, f["caption"], f["quantity"], src, chapter, compare,
                                  f.get("at"), runs, f.get("note", "")))
    numbers = [e.number for e in out]
    missing = sorted(set(declared) - set(numbers))
    dup = sorted({n for n in numbers if numbers.count(n) > 1})
    if missing or dup:
        raise ValueError(f"figure catalogue: missing {missing}, duplicated {dup}")
    return out


@dataclass(frozen=True)
class FigureSpec:
    """One figure to render: its catalogue entry and the lines present."""

    entry: CatalogueEntry
    lines: tuple[Line, ...]

    @property
    def number(self) -> str:
        return self.entry.number

    @property
    def what(self) -> str:
        """What was run: the scenario or sweep (a sweep's values: its controller, the
        varied parameter and its scenario)."""
        e = self.entry
        if e.compare == "values":
            sw = SWEEPS[e.source]
            return (f"{e.source}: {display_name(sw.controllers[0])}, {param_symbol(sw.key)} "
                    f"varied, {sw.scenario}")
        return e.source

    @property
    def caption(self) -> str:
        """The caption with what was run: ``<source caption> (<what>)``, its formulas as
        Unicode (``θ̂(0)``: :func:`~bench.reporting.text.inline_math`; the figure's own title
        draws them as mathtext)."""
        return inline_math(f"{self.entry.caption} ({self.what})")


def outside(controller: str) -> bool:
    """Whether a controller is not one of the package's own (a user's class, an installed
    distribution's, or a name this process does not know: a stored run of one)."""
    from controllers.registry import CONTROLLERS

    cls = CONTROLLERS.get(controller)
    return cls is None or cls.__module__.split(".")[0] != "controllers"


def _outside_runs(scenario: str, have: dict[str, dict[str, Any]]) -> list[RunId]:
    """The runs of ``scenario`` itself (not of a sweep) by controllers from outside the
    package, by name: a scenario's figures show them beside the report pair."""
    sc = SCENARIOS[scenario]
    names = sorted({str(r["controller"]) for r in have.values()
                    if r.get("scenario") == scenario and r.get("group") == scenario
                    and r.get("controller") not in REPORT_PAIR and outside(str(r["controller"]))})
    return [sc.run_id(c) for c in names]


def _lines(e: CatalogueEntry, have: dict[str, dict[str, Any]]) -> tuple[Line, ...]:
    """The lines of a figure whose runs are in ``have`` (rows by ``run_id``)."""

    def present(rids: list[RunId]) -> list[RunId]:
        return [r for r in rids if str(r) in have]

    if e.compare == "runs":
        return tuple(Line(r, display_name(r.controller)) for r in present(list(e.runs)))
    sw = SWEEPS.get(e.source)
    if e.compare == "values":
        assert sw is not None, e
        c = sw.controllers[0]
        return tuple(Line(sw.run_id(v, c), param_label(sw.key, v),
                          SWEEP_STYLES[i % len(SWEEP_STYLES)])
                     for i, v in enumerate(sw.values) if str(sw.run_id(v, c)) in have)
    if sw is None:
        if e.source not in SCENARIOS:  # a scenario of an optional robot not installed
            return ()
        rids = [SCENARIOS[e.source].run_id(c) for c in REPORT_PAIR]
        rids += _outside_runs(e.source, have)
    else:
        at = sw.values[0] if e.at is None else e.at
        rids = [sw.run_id(at, c) for c in sw.controllers]
    return tuple(Line(r, display_name(r.controller)) for r in present(rids))


def figure_specs(rows: list[dict[str, Any]]) -> list[FigureSpec]:
    """The catalogue's figures whose runs are present, with their lines."""
    have = {r["run_id"]: r for r in rows}
    specs = []
    for e in catalogue():
        lines = _lines(e, have)
        if not lines:
            continue
        if e.quantity in STATIC:
            lines = lines[:1]
        specs.append(FigureSpec(e, lines))
    return specs


def _draw(spec: FigureSpec, data: Any) -> Any:
    """The figure of ``spec`` (untitled); ``data(run)`` loads a run."""
    q = spec.entry.quantity
    if q == "diagram":
        return feedback_diagram()
    if q == "desired_xy":
        d = data(spec.lines[0].run)
        return desired_xy_figure(d["t"], d["report_desired"])
    if q.startswith("desired:"):
        return plot_quantity([(data(spec.lines[0].run), Line("", "desired"))], q)
    runs = [(data(ln.run), ln) for ln in spec.lines]
    if q in MULTI_PANEL:
        return MULTI_PANEL[q](runs)
    if q == "ee_error":
        return plot_ee_error(runs)
    return plot_quantity(runs, q)


def make_figures(folder: Path, rows: list[dict[str, Any]], quiet: bool = False) -> list[dict]:
    """Render every figure to ``folder/figures/fig_<number>.png``, titled "Fig. <number> —
    <caption>" (at most two lines), with the catalogue's note under it; progress on stderr
    unless ``quiet``. Returns ``[{number, caption, file, scenario, chapter, title}]`` in
    report order (``title``: the title as drawn)."""
    specs = figure_specs(rows)
    with progress(len(specs), "figures", unit="figure", quiet=quiet) as bar:
        return draw_figures(folder, specs, bar.update)


def draw_figures(folder: Path, specs: list[FigureSpec], done: Any = None) -> list[dict]:
    """Render the figures of ``specs`` (part of :func:`figure_specs`) as :func:`make_figures`
    does, and return their records in order; ``done()`` after each figure. Each figure
    depends only on its runs and the theme, so parts may be drawn in separate processes
    (``make bench``: :func:`bench.pipeline.outputs.write_outputs`), with the same files."""
    cache: dict[RunId | str, dict[str, Any]] = {}

    def data(rid: RunId | str) -> dict[str, Any]:
        if rid not in cache:
            cache[rid] = load_run(folder / "runs" / f"{rid}.npz")
        return cache[rid]

    out = []
    with themed():
        for spec in specs:
            fig = _draw(spec, data)
            title = figure_title(spec.number, spec.entry.caption,
                                 title_chars(float(fig.get_figwidth())), spec.what)
            if spec.entry.quantity in MULTI_PANEL:
                fig.suptitle(title, fontsize=TITLE_SIZE)
            else:
                fig.axes[0].set_title(title, fontsize=TITLE_SIZE)
            if spec.entry.note:
                add_note(fig.axes[0], spec.entry.note)
            rel = f"figures/fig_{spec.number}.png"
            save_figure(fig, folder / rel)
            out.append({"number": spec.number, "caption": spec.caption, "file": rel,
                        "scenario": spec.entry.scenario, "chapter": spec.entry.chapter,
                        "title": title})
            if done is not None:
                done()
    return out
