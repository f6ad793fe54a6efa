"""Metrics of one episode (:class:`~bench.evaluation.metric_fields.Metrics`, JSON and CSV).

The metrics are computed by family: errors (:mod:`bench.evaluation.metrics_errors`),
estimates (:mod:`bench.evaluation.metrics_estimates`) and signals
(:mod:`bench.evaluation.metrics_signals`); this module holds the :class:`Metrics` of a run
and :func:`compute`. Definitions (report order of coordinates, SI units, error
e = desired − actual):

- ``rms_error``, ``max_error``: over the whole run; ``rms_error_after_1s``: over t ≥ 1 s;
- ``theta_hat_final``: estimates at the end (physical sign); ``theta_fluct``: their standard
  deviation over the last second; ``theta_fluct_detrended``: the same after removing a
  least-squares linear trend (so that a still-converging estimate does not count as
  fluctuating, ``docs/claims_inventory.md`` §1.1); ``theta_mean_last``: their mean over the last
  second (θ̄); ``theta_drift``: :math:`|\\hat\\theta_i(T) - \\hat\\theta_i(T - 1\\,s)| /
  |\\hat\\theta_i(T)|`, the relative change over the last second;
- ``theta_tv``, ``theta_overshoot``: the estimates over the transient the figures show, from
  t = 0: the total variation TV_i / |θ_i| and the overshoot O_i past the plant's value
  (:mod:`bench.evaluation.metrics_estimates`; claim C6's "more fluctuating" over the transient);
  ``theta_conv_time``: one entry, the time after which max_i ε_i stays below 5 % (Tar §4.5.1,
  claim T1; ∞ if never within the run, None for a run that diverged);
- error windows ``rms_error_<window>`` (``first_0p5s``, ``first_1s``, ``last_1s``,
  ``0p15_0p35s``, ``0p2_0p3s``, ``0_0p35s``, ``0p25_0p5s``, ``0p5_0p75s``: [a, b) in seconds,
  "0p15" = 0.15, :data:`~bench.evaluation.metrics_errors.WINDOWS`) and
  ``rms_effort_0p15_0p35s`` for the time marks of the claims (§3.4.1, App. H);
- ``rms_effort``: RMS of each controller output;
- ``J_e``: :math:`\\sum_{t_i \\ge 2\\,s} e_i^T W e_i` with W = I (appendix G), in the report's
  error coordinates;
- ``chatter``: share of the power of the control signal above :data:`CHATTER_CUTOFF` Hz over
  t ≥ 1 s, per axis (see :func:`chattering_index`); a run *chatters* when it exceeds
  :data:`CHATTER_LEVEL` on some axis.
- ``theta_hat_initial``: the estimates at t = 0, θ̂(0) (report order, physical sign; in
  chapter 5 the §5.1 model values), so that a claim can compare where the estimates end with
  where they started (claim C22);
- ``rms_velocity_estimate_error``: RMS of the velocity the controller saw minus the true
  one at the instant the input computed from it is applied, per controller coordinate, over
  the samples the run has (see :func:`rms_velocity_estimate_error`; claim C23);
- ``rms_sliding_first_1s``, ``rms_sliding_last_1s``: RMS of the sliding variable
  r = ė + Λe over t < 1 s and over the last second, per controller coordinate, for the laws
  with a slope Λ (the Slotine-Li family; a list of ``None`` for the others; see
  :func:`sliding_variable`; claim T8);
- ``hf_theta``: the high-frequency share of each estimate θ̂_i over t ≥ 1 s (the share of
  its linearly detrended variance above :data:`HF_CUTOFF`, see :func:`hf_share`; claim C35);
  ``hf_theta_amp``: the RMS amplitude of that part relative to |θ_i|
  (:func:`~bench.evaluation.metrics_signals.hf_amplitude`), the absolute reading of C35;
- ``hf_measure``: the same share of the law's accuracy measure, per controller coordinate:
  Kelly's filtered v (the law's own, from its recorded state, :func:`kelly_measure`) or the sliding
  variable s of the laws with a slope Λ (:func:`sliding_variable`), both as the law saw them
  (observer's state, the reference of its instant); a list of ``None`` for the other laws and
  for a run that diverged (claims C14, C35); ``hf_measure_amp``: the RMS amplitude of that
  part [m/s or rad/s].
- ``input_limits``, ``saturation_share``, ``saturation_peak``, ``saturated``: the input
  against the plant's limits (an arm's torque limits), :mod:`bench.evaluation.saturation`;
  a saturated run says so in its status, as a diverged one does;
- ``rank_condition``: concurrent learning's rank condition on its recorded data Σ (rank,
  eigenvalues, share of samples at full rank), :mod:`bench.evaluation.rank_condition`.

The fields, with their index, unit and one-line definition, are declared in
:mod:`bench.evaluation.metric_fields` (the README's metrics table is generated from them).

A run that diverged did not run its course, so none of its error metrics exists: they are
``None`` (empty in ``metrics.csv``, "diverged at t = … s" in the tables), never a number that
could rank it first. What it did run is kept and marked: ``complete`` is False, ``ran_s``
is the time it covered and ``rms_error_until_divergence`` the RMS error over that time
(``None`` when it failed at its first sample);
estimates, effort and chattering cover the same partial time.
"""

from __future__ import annotations

import math
from typing import Any, cast

import numpy as np

from bench.evaluation.metric_fields import Metrics
from bench.evaluation.metrics_errors import (
    WINDOWS,
    error_metrics,
    no_errors,
    rms,
    rms_velocity_estimate_error,
)
from bench.evaluation.metrics_estimates import (
    convergence_time,
    detrended_std,
    overshoot,
    settling,
    total_variation,
)
from bench.evaluation.metrics_signals import (
    CHATTER_CUTOFF,
    CHATTER_LEVEL,
    HF_CUTOFF,
    accuracy_measure,
    chattering_index,
    hf_amplitude,
    hf_share,
    kelly_measure,
    look_ahead,
    sliding_variable,
    slope,
)
from bench.evaluation.rank_condition import rank_condition
from bench.evaluation.saturation import saturation
from bench.sim.episode import Episode

__all__ = ["CHATTER_CUTOFF", "CHATTER_LEVEL", "HF_CUTOFF", "WINDOWS", "Metrics",
           "accuracy_measure", "chattering_index", "compute", "convergence_time",
           "detrended_std", "hf_amplitude", "hf_share", "kelly_measure", "look_ahead",
           "overshoot", "rms_velocity_estimate_error", "sliding_variable", "total_variation"]


def _clean(a: np.ndarray) -> list[float | None]:
    return [float(x) if math.isfinite(x) else None for x in np.atleast_1d(a)]


def compute(ep: Episode, scenario: str = "", label: str = "") -> Metrics:
    """Compute :class:`Metrics` of an episode (error metrics ``None`` if it diverged)."""
    t, e = ep.t, ep.error
    ts = ep.config["control_period"]
    finite = np.isfinite(e).all(1)
    t, e, u, th = t[finite], e[finite], ep.u[finite], ep.theta[finite]
    k, p, n = e.shape[1], th.shape[1], ep.q.shape[1]
    theta_true = np.asarray(ep.theta_true, dtype=float)
    dv = ep.diverged
    last = t >= (t[-1] - 1.0) if len(t) else t
    lam = slope(ep.config, ep.controller)
    # r = ė + Λe of the laws with a slope Λ, an error metric (none for a diverged run)
    r_first: list[float | None] = [None] * n
    r_last: list[float | None] = [None] * n
    if dv is None and lam is not None:
        r = sliding_variable(ep.q[finite], ep.qd[finite], ep.ref_q[finite], ep.ref_qd[finite],
                             lam)
        r_first, r_last = _clean(rms(r[t < 1.0])), _clean(rms(r[last]))
    hf_meas: list[float | None] = [None] * n
    hf_meas_amp: list[float | None] = [None] * n
    measure = accuracy_measure(ep) if dv is None else None
    if measure is not None:
        tm, vm = measure
        hf_meas = _clean(hf_share(vm[tm >= 1.0], ts))
        hf_meas_amp = _clean(hf_amplitude(vm[tm >= 1.0], ts))
    if dv is None:  # J_e on the controlled axes (motor axes in chapter 5), W = I
        errors = {key: (v if key == "J_e" else _clean(v))
                  for key, v in error_metrics(t, e, n).items()}
        errors["rms_error_until_divergence"] = None
    else:  # a run that did not run its course has no error metric; what it ran is kept
        # a run that failed at its first sample ran nothing: no error over it either
        errors = {**no_errors(k),
                  "rms_error_until_divergence": _clean(rms(e)) if len(ep.t) > 1 else None}
    est = {key: _clean(v) for key, v in settling(t, th).items()}
    hf_th = hf_share(th[t >= 1.0], ts) if p else np.zeros(0)
    with np.errstate(divide="ignore", invalid="ignore"):
        hf_th_amp = (hf_amplitude(th[t >= 1.0], ts) / np.abs(theta_true)) if p else np.zeros(0)
    return Metrics(
        scenario=scenario,
        controller=ep.controller,
        label=label or ep.controller,
        coords=list(ep.coords),
        units=list(ep.units),
        theta_names=list(ep.theta_names),
        theta_units=list(ep.theta_units),
        theta_true=_clean(ep.theta_true),
        theta_hat_final=_clean(th[-1] if len(th) else np.full(p, np.nan)),
        theta_at_1s=_clean(th[np.searchsorted(t, 1.0)] if len(t) and t[-1] >= 1.0
                           else np.full(p, np.nan)),
        rms_effort=_clean(rms(u)),
        rms_effort_0p15_0p35s=_clean(rms(u[(t >= 0.15) & (t < 0.35)])),
        chatter=_clean(chattering_index(u[t >= 1.0], ts)),
        complete=dv is None,
        ran_s=float(ep.t[-1] + ts) if len(ep.t) else 0.0,
        diverged=dv is not None,
        diverged_at=None if dv is None else dv["time"],
        diverged_reason=None if dv is None else dv["reason"],
        wall_time_s=ep.wall_time_s,
        input_units=list(ep.input_units),
        theta_hat_initial=_clean(ep.theta[0] if len(ep.theta) else np.full(p, np.nan)),
        # an error metric: none for a run that diverged (never a zero error)
        rms_velocity_estimate_error=(_clean(rms_velocity_estimate_error(
            ep.qd_hat, ep.qd, int(ep.config.get("input_delay", 0)))) if dv is None
            else [None] * int(np.shape(ep.qd)[1] if np.ndim(ep.qd) == 2 else 0)),
        rms_sliding_first_1s=r_first, rms_sliding_last_1s=r_last,
        hf_theta=_clean(hf_th), hf_theta_amp=_clean(hf_th_amp),
        hf_measure=hf_meas, hf_measure_amp=hf_meas_amp,
        theta_tv=_clean(total_variation(th, theta_true) if p else np.zeros(0)),
        theta_overshoot=_clean(overshoot(th, theta_true) if p else np.zeros(0)),
        # ∞ (never converged) is a value here, not a missing one: kept, not cleaned
        theta_conv_time=[convergence_time(t, th, theta_true) if p and dv is None else None],
        **saturation(u, ep.u_limits), rank_condition=rank_condition(ep),
        **cast(dict[str, Any], est),
        **cast(dict[str, Any], errors),
    )
