"""Fair tuning: the same budget of seeded Optuna trials for every controller.

The report's runs use the gains printed in 1991, which favours whichever law was tuned more
carefully. Here every controller gets ``n_trials`` trials of a TPE search over the gains it
declares tunable (``param(..., tune=(lo, hi))``, :class:`benchcore.params.Tune`), minimising
J_e of App. G or another error metric of the run. The problem, its search space (one factor
per gain) and the objective: :mod:`bench.studies.optimize_space`; the result as text:
:mod:`bench.studies.optimize_text`; ``make bench``'s studies and the claims with every
controller tuned: :mod:`bench.studies.fair_tuning`.

Study: one per (scenario, controller, metric, seed [, --set overrides]), named
``<metric>__seed=<s>`` in ``<out>/tuning/<scenario>/<controller>.db`` (SQLite). Trials run
through the benchmark's :class:`~bench.studies.registry.Runner` (cached like every run, in
``runs/opt-<metric>__<scenario>__seed=<s>__trial=<k>__<controller>``), one trial per study at
a time: the trials of one study are sequential, several studies' trials run in parallel
(:func:`optimize_many`). A rerun resumes: finished trials count against the budget
(``n_trials`` in total, not per call); a trial left running by a killed process is rerun with
its stored gains; a study stored by other code or libraries (its fingerprint) is started anew.
The database is checked before Optuna opens it (a folder, text, truncated, locked or another
program's file: one line with the fix) and every stored value is re-checked against its run
before a trial is added (an edited value is refused): :mod:`bench.studies.optimize_db`.

Determinism: trial k's sampler is ``TPESampler(seed=h(seed, k))``, so the trials depend only
on the seed and the values of trials 0 … k−1 (not on how the budget was split over calls),
and the result of a budget n is that of its first n trials.

A diverged run is a *pruned* trial (``TrialState.PRUNED``, user attributes ``diverged_at``
and ``diverged_reason``), never a value: no finite penalty or zero a sampler could rank. The
TPE sampler ranks pruned trials after every complete one, so it learns to avoid the region. A
complete run whose metric does not exist is a failed trial (``FAIL``, ignored by TPE).
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from bench.errors import ResultsError
from bench.studies.optimize_db import check_database, check_values
from bench.studies.optimize_space import COMBINE, Gain, Problem, objective, search_space
from bench.studies.registry import Job, Runner

if TYPE_CHECKING:
    import optuna

#: random (seeded) trials before TPE models the results (trial 0 included)
N_STARTUP = 8
#: the results of the bench's studies carry this ``kind``
KIND = "fair-tuning"


def trial_seed(seed: int, number: int) -> int:
    """The sampler seed of trial ``number`` (independent of earlier calls)."""
    return int(np.random.SeedSequence([seed, number]).generate_state(1)[0])


def fingerprint(problem: Problem, gains: list[Gain]) -> str:
    """What a stored study's values depend on: the episode and metrics code, the libraries,
    the search space and the sampler's settings."""
    import optuna

    from bench.results.key import code_version, library_versions, metrics_version

    blob = json.dumps({"code": code_version(), "metrics": metrics_version(),
                       "libraries": library_versions(), "optuna": optuna.__version__,
                       "space": [[g.key, g.printed, g.lo, g.hi, g.log] for g in gains],
                       "startup": N_STARTUP, "extra": problem.extra,
                       # a per-coordinate objective's rule (J_e is the source's sum, unchanged)
                       **({} if problem.metric == "J_e" else {"combine": COMBINE})},
                      sort_keys=True, default=str)
    return hashlib.sha256(blob.encode()).hexdigest()[:16]


@dataclass
class _Session:
    """An open study: its problem, search space and the trials asked but not told."""

    problem: Problem
    gains: list[Gain]
    fixed: dict[str, Any]
    study: optuna.Study
    path: Path
    stale: list[Any] = field(default_factory=list)
    ran: int = 0

    @classmethod
    def open(cls, problem: Problem, folder: Path) -> _Session:
        import optuna
        from optuna.trial import TrialState

        optuna.logging.set_verbosity(optuna.logging.WARNING)
        gains, fixed = search_space(problem)
        path = problem.storage(folder)
        path.parent.mkdir(parents=True, exist_ok=True)
        check_database(path)  # a folder, text, truncated, locked, another program's: refused
        fp = fingerprint(problem, gains)
        try:
            storage = optuna.storages.RDBStorage(f"sqlite:///{path}")
            st = optuna.create_study(storage=storage, study_name=problem.name,
                                     direction="minimize", load_if_exists=True)
        except Exception as exc:  # SQLAlchemy's errors of a database the checks let through
            raise ResultsError(f"tuning database {path}: Optuna cannot open it "
                               f"({type(exc).__name__}: {str(exc).splitlines()[0][:200]}); "
                               f"delete it to start the study anew, or use another --out"
                               ) from None
        if st.user_attrs.get("fingerprint") != fp:  # new, or stored by other code
            if st.trials or st.user_attrs:
                optuna.delete_study(study_name=problem.name, storage=storage)
                st = optuna.create_study(storage=storage, study_name=problem.name,
                                         direction="minimize")
            st.enqueue_trial({g.key: 1.0 for g in gains})  # trial 0: the gains as printed
            st.set_user_attr("fingerprint", fp)  # last: a study killed before is started anew
        s = cls(problem, gains, fixed, st, path)
        for t in st.get_trials(deepcopy=False, states=(TrialState.RUNNING,)):
            if set(t.params) == {g.key for g in gains}:  # killed while running: rerun it
                s.stale.append(optuna.Trial(st, t._trial_id))
            else:
                st.tell(t.number, state=TrialState.FAIL)
        return s

    def stored_jobs(self) -> list[tuple[Any, Job]]:
        """The complete trials found in the database (not told in this process), with the
        jobs of their runs: what :func:`optimize_many` re-checks."""
        from optuna.trial import TrialState

        keys = {g.key for g in self.gains}
        return [(t, self.job(t.number, t.params))
                for t in self.study.get_trials(deepcopy=False, states=(TrialState.COMPLETE,))
                if set(t.params) == keys]

    def verify(self, stored: list[tuple[Any, Job]], rows: list[dict[str, Any]]) -> None:
        """Refuse the database when a stored value is not its run's metric
        (:func:`bench.studies.optimize_db.check_values`)."""
        check_values(self.path, [
            (t.number, t.value, None if row["diverged"] else objective(row, self.problem.metric),
             str(job.run_id)) for (t, job), row in zip(stored, rows, strict=True)],
            self.problem.metric)

    def _started(self) -> int:
        from optuna.trial import TrialState

        return sum(t.state != TrialState.WAITING for t in self.study.get_trials(deepcopy=False))

    def next(self) -> tuple[Any, Job] | None:
        """The next trial and its job, or None when the budget is spent."""
        import optuna
        from optuna.distributions import FloatDistribution

        if self.stale:
            trial = self.stale.pop(0)
        elif self._started() < self.problem.n_trials:
            n = len(self.study.get_trials(deepcopy=False))
            self.study.sampler = optuna.samplers.TPESampler(
                seed=trial_seed(self.problem.seed, n), n_startup_trials=N_STARTUP)
            trial = self.study.ask({g.key: FloatDistribution(g.lo, g.hi, log=g.log)
                                    for g in self.gains})
        else:
            return None
        return trial, self.job(trial.number, trial.params)

    def job(self, number: int, factors: dict[str, float]) -> Job:
        """The run of trial ``number`` at ``factors``."""
        c = self.problem.controller
        over = {**self.fixed, **{f"{c}.{g.key}": g.value(factors[g.key]) for g in self.gains}}
        return Job(self.problem.run(number), over, f"trial {number}")

    def tell(self, trial: Any, row: dict[str, Any]) -> None:
        """Record a trial's run: its value, or pruned (diverged), or failed (no metric)."""
        from optuna.trial import TrialState

        self.ran += 1
        if row["diverged"]:
            trial.set_user_attr("diverged_at", row.get("diverged_at"))
            trial.set_user_attr("diverged_reason", row.get("diverged_reason"))
            self.study.tell(trial, state=TrialState.PRUNED)
            return
        v = objective(row, self.problem.metric)
        if v is None:
            self.study.tell(trial, state=TrialState.FAIL)
        else:
            self.study.tell(trial, v)

    def result(self) -> tuple[dict[str, Any], Job | None]:
        """The result (JSON-ready) over the first ``n_trials`` trials, and the best's job;
        ``versions``: the libraries and this project (:func:`bench.results.key.versions`)."""
        from optuna.trial import TrialState

        from bench.results.key import versions

        p, c = self.problem, self.problem.controller
        trials = [t for t in self.study.get_trials(deepcopy=False)
                  if t.state != TrialState.WAITING and t.number < p.n_trials]
        state = {TrialState.COMPLETE: "complete", TrialState.PRUNED: "diverged",
                 TrialState.FAIL: "failed", TrialState.RUNNING: "running"}

        def gains_at(t: Any) -> dict[str, Any]:
            return {g.key: g.value(t.params[g.key]) for g in self.gains}

        rows = [{"number": t.number, "state": state.get(t.state, str(t.state)), "value": t.value,
                 "factors": dict(t.params), "diverged_at": t.user_attrs.get("diverged_at")}
                for t in trials]
        done = [t for t in trials if t.state == TrialState.COMPLETE]
        best = min(done, key=lambda t: (t.value, t.number)) if done else None
        first = trials[0] if trials else None
        res: dict[str, Any] = {
            "kind": KIND, "scenario": p.scenario, "controller": c, "metric": p.metric,
            "seed": p.seed, "n_trials": p.n_trials, "extra": p.extra, "study": p.name,
            "storage": str(self.path), "ran_now": self.ran, "versions": versions(),
            "sampler": f"TPE (seed {p.seed}, {N_STARTUP} seeded random startup trials; "
                       "trial 0 = the gains as printed)" + (
                           f"; with {p.n_trials} trials TPE never ran: every trial was one of "
                           "the random start-up trials" if p.n_trials <= N_STARTUP else ""),
            "space": [{"key": g.key, "printed": g.printed, "lo": g.lo, "hi": g.hi,
                       "scale": "log" if g.log else "linear"} for g in self.gains],
            "counts": {s: sum(r["state"] == s for r in rows)
                       for s in ("complete", "diverged", "failed")},
            "printed": {"gains": {g.key: g.printed for g in self.gains},
                        "value": first.value if first is not None else None,
                        "state": rows[0]["state"] if rows else None},
            "best": None if best is None else {
                "number": best.number, "value": best.value, "factors": dict(best.params),
                "gains": gains_at(best), "run_id": str(p.run(best.number))},
            "trials": rows}
        return res, (None if best is None else self.job(best.number, best.params))


def optimize_many(problems: Sequence[Problem], folder: Path, runner: Runner) -> list[dict[str, Any]]:
    """Run (or resume) the studies, one trial of each study per round through ``runner``
    (so different studies run in parallel, the trials of one study in sequence); return
    their results (see :func:`bench.studies.optimize_text.format_result`), each with
    ``best_metrics``: the best trial's metrics row (from the cache), or None."""
    if not callable(runner):
        raise TypeError(f"optimize_many needs a runner (jobs -> rows), not {type(runner).__name__}")
    sessions = [_Session.open(p, Path(folder)) for p in problems]
    # every stored value re-checked against its run (cached: verified, not simulated)
    stored = [(s, s.stored_jobs()) for s in sessions]
    jobs = [job for _, pairs in stored for _, job in pairs]
    stored_rows = iter(runner(jobs) if jobs else [])
    for s, pairs in stored:
        s.verify(pairs, [next(stored_rows) for _ in pairs])
    while True:
        batch = [(s, nxt) for s in sessions if (nxt := s.next()) is not None]
        if not batch:
            break
        rows = runner([job for _, (_, job) in batch])
        for (s, (trial, _)), row in zip(batch, rows, strict=True):
            s.tell(trial, row)
    out = [s.result() for s in sessions]
    best_jobs = {i: job for i, (_, job) in enumerate(out) if job is not None}
    best = dict(zip(best_jobs, runner(list(best_jobs.values())), strict=True)) if best_jobs else {}
    return [{**res, "best_metrics": best.get(i)} for i, (res, _) in enumerate(out)]


def optimize(problem: Problem, folder: Path, runner: Runner) -> dict[str, Any]:
    """One study (:func:`optimize_many`)."""
    return optimize_many([problem], folder, runner)[0]
