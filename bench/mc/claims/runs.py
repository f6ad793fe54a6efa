"""The perturbed runs of the robustness study: perturbation groups, the paired draw of an
episode, and one run of an episode.

**Perturbation sets** are named by a claim id or a robot (the plan's ``[perturb]``: the
claim's own set, else its robot's); a group (:class:`Group`) is the runs sharing a set, so a
run named by two claims of a group runs once per episode. The draw of a key is the same for
every run of the group: ``uniform``/``normal`` draw a factor that multiplies each run's own
nominal value (entry j of a list by the same factor in every run; a scalar nominal takes entry
0's), ``abs-uniform`` and ``choice`` set the value. A draw is applied only to the runs that
read the key; an absolute draw of the key a sweep point sets (e.g. ``theta0_fraction`` of
``B2-theta0``) would erase the point and is refused (:func:`build_group`).

Each run of a group carries a row key: the hash of its run's nominal cache key
(:func:`bench.results.key.config_hash`: configuration, controller, episode code, libraries), the
group's perturbations and their shapes, the seed, the fixed overrides and the metrics version
(what :mod:`bench.mc.claims.study` reuses a stored row by).
"""

from __future__ import annotations

import hashlib
import json
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from bench.errors import ConfigError
from bench.experiments.applies import seed_acts
from bench.experiments.runid import RunId
from bench.experiments.scenarios import SCENARIOS, SWEEPS, get_scenario
from bench.mc import perturb
from bench.mc.tasks import flatten_metrics


def point_overrides(rid: RunId) -> dict[str, Any]:
    """The overrides that define a run on its scenario (a sweep point: the sweep's keys)."""
    if not rid.study:
        return {}
    sw = SWEEPS[rid.study]
    return {**sw.extra, **rid.overrides()}


def case_of(rid: RunId) -> str:
    """A run without its controller (a scenario, or a sweep point): what its controllers
    are compared on."""
    return str(rid).rsplit("__", 1)[0]


def chapter_of(rid: RunId) -> str:
    """The report chapter of a run (its sweep's, else its scenario's)."""
    return SWEEPS[rid.study].chapter if rid.study in SWEEPS else SCENARIOS[rid.scenario].chapter


@dataclass
class Group:
    """The runs sharing one perturbation set, with what each reads and its nominal values."""

    name: str
    specs: tuple[perturb.Perturbation, ...]
    runs: list[RunId] = field(default_factory=list)
    readers: dict[str, list[str]] = field(default_factory=dict)  # run id -> keys it reads
    nominal: dict[str, dict[str, Any]] = field(default_factory=dict)  # run id -> key -> value
    seeded: dict[str, bool] = field(default_factory=dict)  # run id -> the run seed is free
    #: run id -> what decides whether the run seed acts (observer, encoder.noise; seed_acts),
    #: and the names under which the run holds the drawn keys
    sensing: dict[str, dict[str, Any]] = field(default_factory=dict)
    names: dict[str, dict[str, str]] = field(default_factory=dict)
    unit: dict[str, Any] = field(default_factory=dict)  # key -> 1.0 or [1.0] * n (shape)
    keys: dict[str, str] = field(default_factory=dict)  # run id -> row key


def _reads(p: perturb.Perturbation, rid: RunId, ov: dict[str, Any]) -> tuple[bool, Any]:
    """Whether a run reads key ``p.key`` (resolving its scenario with a value of it), and
    its nominal value there; a relative draw of a key the run leaves unset (``None``: decided
    by the robot) does not apply to it."""
    sc = get_scenario(rid.scenario)
    nom = sc.effective(ov, rid.controller)
    name = perturb.canonical(p.key, nom)
    if name is not None and nom[name] is None and p.relative:
        return False, None  # unset ("decided by the robot"): a factor of nothing
    try:
        perturb.check([p], sc, [rid.controller], ov, zero_ok=True)
    except ConfigError:
        if name is not None:
            raise  # read, but refused (e.g. a relative draw of a non-numeric value)
        return False, None
    return True, (nom[name] if name is not None else None)


def _shape(values: list[Any]) -> Any:
    """The unit nominal of a key: a list of ones as long as the longest list, else 1.0."""
    n = max((len(v) for v in values if isinstance(v, list | tuple)), default=0)
    return [1.0] * n if n else 1.0


def build_group(name: str, specs: Sequence[str], runs: Sequence[RunId], seed: int,
                base: dict[str, Any], strict: bool = True) -> Group:
    """Resolve a group: which run reads which key, nominal values, shapes, row keys.

    ``strict=False`` (a selection of chapters, whose runs may be a part of the set's): a key
    no selected run reads is dropped instead of refused.

    Raises:
        ConfigError: (strict) a key no run of the group reads; an absolute draw of a sweep
            point's key; a relative draw of a non-numeric value.
    """
    from bench.results.key import code_version, config_hash, library_versions, metrics_version

    g = Group(name, tuple(perturb.parse(s) for s in specs), list(runs))
    version, libs, mver = code_version(), library_versions(), metrics_version()
    for rid in g.runs:
        r, ov = str(rid), {**base, **point_overrides(rid)}
        g.readers[r], g.nominal[r] = [], {}
        nom = get_scenario(rid.scenario).effective(ov, rid.controller)
        defining = {perturb.canonical(k, nom) or k for k in point_overrides(rid)}
        for p in g.specs:
            read, nominal = _reads(p, rid, ov)
            if not read:
                continue
            if not p.relative and (perturb.canonical(p.key, nom) or p.key) in defining:
                raise ConfigError(f"perturbation {p.text}: an absolute draw would replace "
                                  f"{p.key}, which defines the run {r}; use a relative one")
            g.readers[r].append(p.key)
            g.nominal[r][p.key] = nominal
        g.seeded[r] = "seed" not in ov
        g.sensing[r] = {k: nom.get(k) for k in ("observer", "encoder.noise")}
        g.names[r] = {p.key: perturb.canonical(p.key, nom) or p.key for p in g.specs}
    if not strict:
        g.specs = tuple(p for p in g.specs if any(p.key in g.readers[str(rid)] for rid in g.runs))
    for p in g.specs:
        vals = [g.nominal[str(rid)][p.key] for rid in g.runs if p.key in g.readers[str(rid)]]
        if not vals:
            raise ConfigError(f"perturbation {p.text} (set {name!r}): no run of the set reads "
                              f"{p.key} (runs: {', '.join(map(str, g.runs))})")
        g.unit[p.key] = _shape(vals) if p.kind != "choice" else None
    for rid in g.runs:
        sc = get_scenario(rid.scenario)
        cfg = sc.effective({**base, **point_overrides(rid)}, rid.controller)
        blob = json.dumps({"run": config_hash(cfg.record(), rid.controller, version, libs),
                           "specs": [p.text for p in g.specs], "unit": g.unit, "seed": seed,
                           "base": base, "metrics": mver}, sort_keys=True, default=str)
        g.keys[str(rid)] = hashlib.sha256(blob.encode()).hexdigest()[:16]
    return g


def _apply(p: perturb.Perturbation, drawn: Any, nominal: Any) -> Any:
    """A run's value of a drawn key: a relative factor times its nominal value, or the
    absolute value (entries as the nominal's; a scalar nominal takes entry 0)."""
    if p.kind == "choice":
        return drawn
    if isinstance(nominal, list | tuple):
        entries = drawn if isinstance(drawn, list) else [drawn] * len(nominal)
        return [_apply(p, entries[j], x) for j, x in enumerate(nominal)]
    x = drawn[0] if isinstance(drawn, list) else drawn
    if not p.relative:
        return float(x)
    v = float(nominal) * float(x)
    return round(v) if isinstance(nominal, int | np.integer) else v


def episode_tasks(g: Group, episodes: Sequence[int], seed: int,
                  base: dict[str, Any]) -> list[dict[str, Any]]:
    """The specs of the group's runs in the given episodes (one draw per episode, applied
    to every run of the group)."""
    out = []
    for i in episodes:
        rng = np.random.default_rng(np.random.SeedSequence([seed, i]))
        drawn = perturb.draw(list(g.specs), dict(g.unit), rng)
        eseed = int(rng.integers(2**31 - 1))
        for rid in g.runs:
            r = str(rid)
            applied = {p.key: _apply(p, drawn[p.key], g.nominal[r][p.key])
                       for p in g.specs if p.key in g.readers[r]}
            # the run seed where it can act in this episode (a draw can turn the noise on)
            seeded = g.seeded[r] and seed_acts(
                {**g.sensing[r], **{g.names[r][k]: v for k, v in applied.items()}})
            ov = {**base, **point_overrides(rid), **({"seed": eseed} if seeded else {}),
                  **applied}
            out.append({"group": g.name, "episode": i, "run": rid.to_dict(), "run_id": r,
                        "overrides": ov, "draw": applied, "episode_seed": eseed,
                        "key": g.keys[r],
                        "choice": [p.key for p in g.specs if p.kind == "choice"]})
    return out


def run_case(spec: dict[str, Any]) -> dict[str, Any]:
    """One run of one episode (a pure function of ``spec``; picklable): its row."""
    from bench.experiments.episode import run_episode

    rid = RunId.from_dict(spec["run"])
    cfg = get_scenario(rid.scenario).effective(spec["overrides"], rid.controller)
    return _case_row(spec, run_episode(cfg, rid.controller))


def _case_row(spec: dict[str, Any], ep: Any) -> dict[str, Any]:
    """The row of a spec and its episode."""
    from bench.evaluation.metrics import compute
    from benchcore.jsonio import dumps_strict

    rid = RunId.from_dict(spec["run"])
    met = compute(ep, rid.scenario).to_dict()
    row: dict[str, Any] = {"group": spec["group"], "episode": spec["episode"],
                           "run_id": spec["run_id"], "case": case_of(rid),
                           "scenario": rid.scenario, "controller": rid.controller,
                           "episode_seed": spec["episode_seed"], "key": spec["key"]}
    for k, v in spec["draw"].items():
        if k in spec["choice"]:
            row[k] = json.dumps(v)
        elif isinstance(v, list):
            row.update({f"{k}[{j}]": x for j, x in enumerate(v)})
        else:
            row[k] = v
    row.update(flatten_metrics(met))
    met.pop("wall_time_s", None)  # would make two tables of the same study differ
    row["metrics_json"] = dumps_strict(met)
    return row


def run_task(task: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """The rows of a task (runs of one run id, :func:`batches`; a pure function of it;
    picklable): its episodes stepped together by the batched loop where it can stack them
    (:func:`bench.experiments.episode.run_episodes`; the same records as one by one)."""
    from bench.experiments.episode import run_episodes

    rids = [RunId.from_dict(s["run"]) for s in task]
    if len(task) < 2 or len({(r.scenario, r.controller) for r in rids}) > 1:
        return [run_case(s) for s in task]
    sc, c = get_scenario(rids[0].scenario), rids[0].controller
    eps = run_episodes([sc.effective(s["overrides"], c) for s in task], c)
    return [_case_row(s, ep) for s, ep in zip(task, eps, strict=True)]


def batches(specs: list[dict[str, Any]], jobs: int) -> list[list[dict[str, Any]]]:
    """Specs grouped by run (a worker reuses the run's compiled model), in batches of about
    a quarter of the work per worker, at most 16 episodes."""
    batch = max(1, min(16, math.ceil(len(specs) / (4 * max(1, jobs)))))
    by: dict[tuple[str, str], list[dict[str, Any]]] = {}
    for s in specs:
        by.setdefault((s["group"], s["run_id"]), []).append(s)
    return [grp[j:j + batch] for grp in by.values() for j in range(0, len(grp), batch)]
