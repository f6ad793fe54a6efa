"""The problem of a fair-tuning study (:mod:`bench.studies.optimize`): which run, which metric,
seed and budget; the gains searched and the value a run scores.

Objective: the error metric of the run (:data:`OBJECTIVES`), by default

.. math::

    J_e = \\sum_{t_i \\ge 2\\,s} e_i^T e_i \\quad \\text{(App. G)}

the source's own criterion (WFW 91.044 App. G defines it as this sum over the samples, so it
is kept as the source writes it: m² + rad² on the RT robot, m² on the XY table). A
per-coordinate metric :math:`m_j` (an RMS error per coordinate, in m or rad) is scored by
its geometric mean

.. math::

    G = \\Big(\\prod_{j=1}^{n} m_j\\Big)^{1/n} = \\exp\\Big(\\frac{1}{n}\\sum_j \\ln m_j\\Big),

never by a root sum of squares, which would add m² to rad²: writing coordinate j in another
unit, :math:`m_j \\to c_j m_j`, multiplies G by the constant :math:`(\\prod_j c_j)^{1/n}`, so
the ranking of the trials, and the gains chosen, are the same whatever the units (the root
sum of squares' optimum moves toward the coordinate written with the larger numbers). A
coordinate at 0 gives G = 0.

Search space: one factor per gain, ``gain = printed × f``, the same ``f`` for every axis (or
parameter), log-uniform over the declared factor range (clipped to the gain's value range):
the printed ratios between axes (e.g. K_d ∝ H(q0)) are kept, and the search has 3–4
dimensions instead of one per axis (Γ⁻¹ alone has 40 entries on the PUMA), which a budget of
some 16 trials can search. Gains of the adaptation rule are left out when ``adapt`` is false;
a gain the user sets (``--set``) is held at that value. Trial 0 is the gains as printed
(all factors 1), so a tuned controller is never worse than printed.
"""

from __future__ import annotations

import hashlib
import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from bench.errors import ConfigError, OutOfRangeError, UnknownNameError
from bench.experiments.runid import RunId
from bench.experiments.scenarios import get_scenario

#: the metrics a study may minimise (per-coordinate ones as their geometric mean)
OBJECTIVES = ("J_e", "rms_error", "rms_error_after_1s", "rms_error_after_0p5s",
              "rms_error_first_0p5s", "max_error")
#: the largest budget accepted
MAX_TRIALS = 10_000
#: the budget of a study unless set, and of each of ``make bench``'s
BENCH_TRIALS = 16


@dataclass(frozen=True)
class Problem:
    """One study: a controller on a scenario, the metric minimised, seed and budget.

    Attributes:
        scenario, controller: the run.
        metric: one of :data:`OBJECTIVES`.
        seed: the sampler's seed, an integer in [0, 2³² − 1].
        n_trials: the total budget, in [1, :data:`MAX_TRIALS`].
        extra: configuration keys set for every trial (``--set``).
    """

    scenario: str
    controller: str
    metric: str = "J_e"
    seed: int = 0
    n_trials: int = BENCH_TRIALS
    extra: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        import controllers

        get_scenario(self.scenario)
        controllers.get(self.controller)
        if self.metric not in OBJECTIVES:
            raise UnknownNameError("metric", self.metric, OBJECTIVES)
        for name, v, lo, hi in (("trials", self.n_trials, 1, MAX_TRIALS),
                                ("seed", self.seed, 0, 2**32 - 1)):
            if isinstance(v, bool) or not isinstance(v, int) or not lo <= v <= hi:
                raise OutOfRangeError(name, v, f"an integer in [{lo}, {hi}]")

    @property
    def set_hash(self) -> str:
        """8 hex digits naming the ``extra`` keys ("" without)."""
        if not self.extra:
            return ""
        blob = json.dumps(self.extra, sort_keys=True, default=str)
        return hashlib.sha256(blob.encode()).hexdigest()[:8]

    @property
    def name(self) -> str:
        """The study's name in its storage."""
        return f"{self.metric}__seed={self.seed}" + (f"__set={self.set_hash}" if self.extra else "")

    def storage(self, folder: Path) -> Path:
        """``<folder>/tuning/<scenario>/<controller>.db``."""
        return Path(folder) / "tuning" / self.scenario / f"{self.controller}.db"

    def run(self, number: int) -> RunId:
        """The run of trial ``number``."""
        point: tuple[tuple[str, Any], ...] = (("seed", self.seed), ("trial", number))
        if self.extra:
            point += (("set", self.set_hash),)
        return RunId(self.scenario, self.controller, f"opt-{self.metric}", point)


@dataclass(frozen=True)
class Gain:
    """A searched gain: its key, printed value and factor range."""

    key: str
    printed: float | tuple[float, ...]
    lo: float
    hi: float
    log: bool

    def value(self, f: float) -> float | list[float]:
        """The gain at factor ``f``."""
        if isinstance(self.printed, tuple):
            return [x * f for x in self.printed]
        return self.printed * f


def search_space(problem: Problem) -> tuple[list[Gain], dict[str, Any]]:
    """The searched gains and the overrides every trial shares (``extra``, and the
    §5.3-designed gains pinned with ``omega0`` unset, so that a factor applies to them).

    Raises:
        ConfigError: the configuration is invalid, no gain is tunable, or J_e is undefined.
    """
    import controllers
    from bench.experiments.design import designed_gains
    from bench.studies.tuning import JE_FROM_S, je_defined
    from controllers.gains import Adaptation

    cfg = get_scenario(problem.scenario).effective(problem.extra, problem.controller)
    c = problem.controller
    if problem.metric == "J_e" and not je_defined(cfg)[0]:
        raise ConfigError(f"J_e is undefined: it sums the errors for t >= {JE_FROM_S:g} s "
                          f"(App. G), but the episode lasts {cfg['duration']:g} s")
    params = controllers.get(c).Params
    specs, fixed = params.specs(), dict(problem.extra)
    if cfg["omega0"] is not None:
        fixed["omega0"] = None
        fixed.update({f"{c}.{g}": cfg[f"{c}.{g}"] for g in designed_gains(1.0, None,
                     np.eye(1), 1) if f"{c}.{g}" in cfg})
    skip = set(Adaptation.specs()) if not cfg["adapt"] else set()
    gains = []
    for key, tune in params.tunable().items():
        v = cfg.get(f"{c}.{key}")
        if key in skip or v is None or f"{c}.{key}" in cfg.explicit:
            continue
        a = np.abs(np.atleast_1d(np.asarray(v, dtype=float)))
        if not a.any():
            continue  # a zero gain has no scale
        spec = specs[key]
        lo = max(tune.lo, spec.lo / a[a > 0].min()) if spec.lo > 0 else tune.lo
        hi = min(tune.hi, spec.hi / a.max())
        printed = tuple(float(x) for x in v) if isinstance(v, list | tuple) else float(v)
        gains.append(Gain(key, printed, lo, hi, tune.scale == "log"))
    if not gains:
        raise ConfigError(f"controller {c} declares no tunable gain that this run uses "
                          f"(declared: {', '.join(params.tunable()) or 'none'})")
    return gains, fixed


#: how a per-coordinate metric is scored (a stored study scored otherwise is started anew)
COMBINE = "geometric mean over the coordinates"


def geometric_mean(values: list[float]) -> float:
    """:math:`(\\prod_j m_j)^{1/n}` of non-negative values (0 if one is 0; the module
    docstring: the same ranking whatever the coordinates' units)."""
    if any(x < 0 for x in values):
        raise ValueError(f"a geometric mean of non-negative values, got {values}")
    if not values or min(values) == 0.0:
        return 0.0 if values else math.nan
    return math.exp(math.fsum(math.log(x) for x in values) / len(values))


def objective(row: dict[str, Any], metric: str) -> float | None:
    """The metric of a metrics row (a per-coordinate list: its geometric mean,
    :func:`geometric_mean`); None if it does not exist or is not finite."""
    v = row.get(metric)
    if isinstance(v, list):
        v = None if not v or any(x is None for x in v) else geometric_mean(
            [float(x) for x in v])
    return None if v is None or not math.isfinite(v) else float(v)
