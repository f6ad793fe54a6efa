"""The robustness study run, resumed and summarised: its files, the reuse of stored runs, and
the lines ``make bench`` prints.

**Files** (``out_dir``, every file atomic; :func:`run_robustness`):

- ``runs.parquet``: one row per (group, episode, run): the applied draw, the flattened
  metrics (:func:`bench.mc.tasks.flatten_metrics`) and the whole metrics row as strict JSON;
- ``checks.parquet``: tidy (claim, check, episode, value, holds, measured);
- ``summary.json``: the plan, per claim and check the robustness, per case (a run without
  its controller) the statistics of :func:`bench.mc.stats.summarize`, and the versions
  (:func:`bench.results.key.versions`).

**Reuse.** Each row of ``runs.parquet`` carries its run's key
(:func:`bench.mc.claims.runs.build_group`). A rerun keeps the rows whose key is unchanged
and computes only the missing (episode, run) pairs, so a larger N extends the study, a new
claim adds only its runs, and an interrupted study resumes (rows are checkpointed).
``checks.parquet`` and ``summary.json`` are derived and rewritten every time (claims and
thresholds are not in the key: changing them reruns nothing). Stored rows are verified first
(:mod:`bench.mc.store`: schema, per-row digest); damaged ones are recomputed with one line.
"""

from __future__ import annotations

import sys
import time
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from bench.errors import OutOfRangeError
from bench.evaluation import robustness as rb
from bench.mc.claims.evaluate import case_stats, evaluate
from bench.mc.claims.plan import Plan, load_plan, prepare
from bench.mc.claims.runs import batches, episode_tasks, run_task
from bench.mc.schedulers import Scheduler, get_scheduler
from bench.mc.store import read_rows, to_table, write_table
from bench.mc.study import FIXED, drain

#: the metadata key of ``runs.parquet`` (rows carry their own keys)
FILE_KEY = "robustness-runs-v1"
#: columns every stored row has (never null), and their types (:func:`bench.mc.store.read_rows`)
REQUIRED = {"group": "string", "episode": "int64", "run_id": "string", "key": "string"}


def _tidy_table(tidy: list[dict[str, Any]]) -> Any:
    import pyarrow as pa

    cols = {"claim": pa.string(), "check": pa.int64(), "episode": pa.int64(),
            "value": pa.float64(), "holds": pa.bool_(), "measured": pa.bool_()}
    return pa.table({c: pa.array([r[c] for r in tidy], type=t) for c, t in cols.items()})


def run_robustness(out_dir: str | Path, plan: Plan | None = None, *, jobs: int = 1,
                   episodes: int | None = None, table: list[dict[str, Any]] | None = None,
                   overrides: dict[str, Any] | None = None,
                   chapters: Sequence[str] | None = None, scheduler: Scheduler | None = None,
                   quiet: bool = True, checkpoint_s: float = 10.0) -> dict[str, Any]:
    """Run (or resume) the robustness study; write its files; return ``summary.json``
    (``{}``, nothing written, when ``chapters`` select no claim).

    Args:
        out_dir: the study's folder (``make bench``: ``results/robustness``).
        plan: the plan (default: :func:`load_plan`).
        jobs: worker processes when ``scheduler`` is None (results do not depend on it).
        episodes: N instead of the plan's (``--mc N``).
        table: the claims (default: ``claims.toml``).
        overrides: fixed keys of every run (e.g. ``{"duration": 0.5}`` in tests).
        chapters: only the claims whose runs lie in these chapters (``--only``).
        scheduler: where the runs go (:mod:`bench.mc.schedulers`); closed by the caller.
        quiet: no progress bar.
        checkpoint_s: seconds between checkpoints of ``runs.parquet``.

    Raises:
        ConfigError: a bad plan (see :func:`prepare`), ``jobs`` < 1.
    """
    from bench.progress import progress
    from bench.results.key import versions
    from benchcore.jsonio import write_json

    plan = (load_plan() if plan is None else plan).with_episodes(episodes)
    if isinstance(jobs, bool) or not isinstance(jobs, int) or jobs < 1:
        raise OutOfRangeError("jobs", jobs, "an integer >= 1")
    base = dict(overrides or {})
    prep = prepare(plan, table, base=base, chapters=chapters)
    if not prep.claims:
        return {}  # no claim of the selected chapters
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    path = out / "runs.parquet"
    want = {g.name: g for g in prep.groups.values()}
    stored: dict[tuple[str, int, str], dict[str, Any]] = {}  # valid rows of this plan
    other: dict[tuple[str, int, str], dict[str, Any]] = {}  # rows of runs not in it: kept
    found = read_rows(path, FILE_KEY, REQUIRED)
    if found.note:
        print(found.note, file=sys.stderr, flush=True)
    for r in found.rows:
        g, k = want.get(r["group"]), (r["group"], r["episode"], r["run_id"])
        if g is None or r["run_id"] not in g.keys:
            other[k] = r
        elif g.keys[r["run_id"]] == r["key"]:
            stored[k] = r
    specs = []
    for g in prep.groups.values():
        todo = sorted({i for i in range(plan.episodes) for rid in g.runs
                       if (g.name, i, str(rid)) not in stored})
        specs += [s for s in episode_tasks(g, todo, plan.seed, base)
                  if (g.name, s["episode"], s["run_id"]) not in stored]
    rows = {**other, **stored}
    own = scheduler is None
    sched: Scheduler = get_scheduler(None, jobs) if own else scheduler  # type: ignore[assignment]

    def checkpoint() -> None:
        write_table(path, to_table([rows[k] for k in sorted(rows)], FILE_KEY, FIXED))

    t0 = time.perf_counter()
    bar = progress(len(specs), f"robustness ({sched.description})", unit="run", quiet=quiet,
                   leave=False)
    drain(sched, run_task, batches(specs, jobs), rows,
          lambda r: (r["group"], r["episode"], r["run_id"]), checkpoint, bar, checkpoint_s,
          close=own)
    wall = time.perf_counter() - t0
    if specs or not path.exists():
        checkpoint()
    tidy, claims = evaluate(prep, rows)
    write_table(out / "checks.parquet", _tidy_table(tidy))
    summary = {
        "episodes": plan.episodes, "seed": plan.seed, "claims": claims,
        "perturb": {g.name: [p.text for p in g.specs] for g in prep.groups.values()},
        "applied": {r: keys for g in prep.groups.values() for r, keys in g.readers.items()},
        "cases": case_stats(prep, rows), "figures": [c for c in plan.figures],
        "note": plan.note, "overrides": base, "computed": len(specs),
        "reused": sum(1 for g in prep.groups.values() for i in range(plan.episodes)
                      for rid in g.runs if (g.name, i, str(rid)) in stored),
        "wall_time_s": wall, "confidence": rb.CONFIDENCE, "versions": versions(),
    }
    write_json(out / "summary.json", summary)
    return summary


def _g(x: Any, fmt: str = ".4g") -> str:
    return "—" if x is None else format(float(x), fmt)


def format_robustness(summary: Mapping[str, Any]) -> str:
    """The robustness lines printed by ``make bench``."""
    lines = [f"robustness over {summary['episodes']} perturbed episodes "
             f"(seed {summary['seed']}; {summary['computed']} runs computed, "
             f"{summary['reused']} reused):"]
    for cl in summary["claims"]:
        lines.append(f"  {cl['id']:4s} [{cl['label']}]")
        for c in cl["checks"]:
            if c["label"] == "not evaluated":
                lines.append(f"         --  {c['text']}: {c['reason']}")
                continue
            lines.append(f"         {c['label']:8s} held {c['held']}/{c['n']} "
                         f"[{_g(c['share_ci_low'], '.2f')}, {_g(c['share_ci_high'], '.2f')}], "
                         f"median {_g(c['median'])} [{_g(c['median_ci_low'])}, "
                         f"{_g(c['median_ci_high'])}]"
                         + (f", {c['n_unmeasured']} unmeasured" if c["n_unmeasured"] else "")
                         + f": {c['text']}")
    return "\n".join(lines)
