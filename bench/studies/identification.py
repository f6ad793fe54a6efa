"""The identification study: simulate an arm on its exciting trajectory, identify it from the
noisy log, and start Slotine-Li from the vendor's model and from the identified one.

For a robot and a scenario of it (default the PUMA 560's ``puma-friction``: the plant has
RTB's joint friction, the controller's model has friction columns but the file, the
"vendor's model", has no friction, so its estimates start at 0):

1. **the log**: computed torque with the vendor's model tracks the robot's exciting
   trajectory for :data:`LOG_DURATION` s at 1 ms; the stored run's q, q̇ and applied torque
   (link-side: the arm's motors are ideal torque sources) get white Gaussian sensor noise of
   :data:`NOISE` (σ per signal, seeded), and the plant's torque limits, if any, are reported
   with the share of samples at a limit;
2. **identification** (:func:`~bench.identification.identify.identify`, WLS, the last
   :data:`VALIDATE` of the log held out): the estimate against the plant's true base parameters
   (share within 2 standard errors, largest error in standard errors) and the held-out torque
   RMS against the torque noise, on the moving joints and on every sample (the computed
   torque of the vendor's model does not compensate friction, so joints stick at their
   reversals: there the plant's dry friction is anything within ±its level);
3. **adaptation**: Slotine-Li on the scenario from (a) the vendor's model
   (``theta0_fraction = 1``: the file's base parameters) and (b) the identified ones
   (``theta0`` = the estimate), the same gains; the RMS tracking error of each and their ratio.

The robot and scenario are parameters (:func:`identification_study`); the registered study
runs the PUMA 560.
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any, cast

import numpy as np

from bench.experiments.runid import RunId
from bench.results.npz import load_run
from bench.robots.panda_files import available as vendor_available
from bench.studies.registry import Job, Runner, StudyFn, study

CHAPTER = "arms"
#: the log's length [s] (Gaz et al.'s trajectory lasts 21 s)
LOG_DURATION = 21.0
#: sensor noise σ: q [rad], q̇ [rad/s], τ [N m] (stated, not measured: an encoder of ~17 bits
#: on q, a filtered-difference velocity, a torque sensor of 0.5 % of 100 N m)
NOISE = {"q": 1e-5, "dq": 1e-3, "tau": 0.5}
VALIDATE = 0.25
SEED = 0


def _log_job(name: str, scenario: str, duration: float, chapter: str) -> Job:
    from bench.experiments.scenarios import get_scenario

    own = get_scenario(scenario).config.get("duration")
    over = {} if own == duration else {"duration": duration}  # the scenario's own run
    return Job(RunId(scenario, "computed_torque", name, tuple(over.items())), over,
               chapter=chapter)


def _torque_limits(robot: Any, tau: np.ndarray) -> dict[str, Any]:
    """The plant's actuator torque limits and the share of log samples at one."""
    import mujoco

    m = mujoco.MjModel.from_xml_path(str(robot.info.scene_file))
    lim = []
    for j in robot.info.joints:
        jid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, j)
        on = bool(m.jnt_actfrclimited[jid]) and bool(robot.torque_limits)
        lim.append(float(m.jnt_actfrcrange[jid][1]) if on else None)
    at = [float(np.mean(np.abs(tau[:, i]) >= 0.999 * lv)) if lv is not None else 0.0
          for i, lv in enumerate(lim)]
    return {"limits": lim, "share_at_limit": at, "max_abs_tau": np.abs(tau).max(0).tolist()}


def run_identification_study(folder: Path, runner: Runner, name: str, robot: str,
                             scenario: str, adapt_scenario: str | None = None,
                             log_duration: float = LOG_DURATION,
                             duration: float | None = None,
                             chapter: str = CHAPTER) -> dict[str, Any]:
    """The study of the module docstring for ``robot``: the log from ``scenario``
    (``log_duration`` [s]), Slotine-Li on ``adapt_scenario`` (default ``scenario``) for
    ``duration`` [s] (None: the scenario's). The identification's columns are the log
    scenario's controller model (``plant.model()``: with its friction columns), those of the
    truth :meth:`theta_true` and of the adaptive runs' θ̂."""
    from bench.experiments.resolve import build_robot
    from bench.experiments.scenarios import get_scenario
    from bench.identification.identify import identify
    from bench.identification.log import Log

    adapt = adapt_scenario or scenario
    log_job = _log_job(name, scenario, log_duration, chapter)
    row = runner([log_job])[0]
    d = load_run(folder / "runs" / f"{log_job.run_id}.npz")
    plant = build_robot(d["config"])
    rng = np.random.default_rng(SEED)
    q, dq, tau = d["q"], d["qd"], d["tau"]
    log = Log(d["t"], q + NOISE["q"] * rng.standard_normal(q.shape),
              dq + NOISE["dq"] * rng.standard_normal(dq.shape),
              tau + NOISE["tau"] * rng.standard_normal(tau.shape), log_job.run_id)
    model = plant.model()
    t0 = time.perf_counter()
    res = identify(cast(Any, model), log, robot=robot, validate=VALIDATE)
    seconds = time.perf_counter() - t0
    truth = plant.theta_true()
    z = (res.theta - truth) / res.fit.se
    # the friction columns' "truth" on a plant whose friction is another law (panda-real's
    # sigmoid) is only that law's nearest constant: reported apart from the rigid body's
    fric = {c.name for c in model.friction}
    rigid = np.array([nm not in fric for nm in res.fit.names])
    ctrl = "slotine_li"
    dur = {} if duration is None else {"duration": duration}
    starts = {"vendor": {"theta0_fraction": 1.0, **dur},
              "identified": {"theta0": res.theta.tolist(), **dur}}
    jobs = [Job(RunId(adapt, ctrl, name, (("start", k),)), over, chapter=chapter)
            for k, over in starts.items()]
    rows = runner(jobs)
    sc = get_scenario(adapt)
    rms = {k: r["rms_error"] for k, r in zip(starts, rows, strict=True)}
    total = {k: float(np.sqrt(np.mean(np.square(v)))) if None not in v else None
             for k, v in rms.items()}
    out: dict[str, Any] = {
        "robot": robot, "scenario": scenario, "adapt_scenario": adapt,
        "log_run": log_job.run_id, "log_duration": log_duration,
        "identify_seconds": seconds,
        "log_diverged": row["diverged"], "noise": NOISE, "validate": VALIDATE,
        "torque": _torque_limits(plant, tau),
        "parameters": [{"name": nm, "estimate": float(th), "truth": float(tr), "se": float(se),
                        "error_in_se": float(zz)}
                       for nm, th, tr, se, zz in zip(res.fit.names, res.theta, truth,
                                                     res.fit.se, z, strict=True)],
        "share_within_2se": float(np.mean(np.abs(z) < 2.0)), "max_abs_z": float(np.abs(z).max()),
        "share_within_2se_rigid": float(np.mean(np.abs(z[rigid]) < 2.0)),
        "max_abs_z_rigid": float(np.abs(z[rigid]).max()),
        "friction": {nm: {"estimate": float(th), "truth": float(tr), "se": float(se)}
                     for nm, th, tr, se, r in zip(res.fit.names, res.theta, truth, res.fit.se,
                                                  rigid, strict=True) if not r},
        "condition_number": res.fit.cond, "unidentified": list(res.fit.unidentified),
        "validation_rms": res.validation_rms.tolist() if res.validation_rms is not None
        else None,
        "validation_rms_all_rows": res.validation_rms_all.tolist()
        if res.validation_rms_all is not None else None,
        "runs": [j.run_id for j in jobs], "rms_error": rms, "rms_error_total": total,
        "duration": float(duration if duration is not None else sc.config.get("duration", 0.0)),
    }
    vr = out["validation_rms"]
    # the held-out prediction's worst joint against the noise floor: max_j |RMS_j / σ_τ − 1|
    out["validation_rms_vs_noise"] = None if vr is None else float(
        np.max(np.abs(np.asarray(vr) / NOISE["tau"] - 1.0)))
    v, i = total["vendor"], total["identified"]
    out["ratio_identified_to_vendor"] = None if not (v and i is not None) else i / v
    vr = out["validation_rms"]
    out["table"] = "\n".join([
        f"{name}: {robot} identified from {log_duration:g} s of computed torque on {scenario}'s "
        f"exciting trajectory, noise σ q {NOISE['q']:g} rad, q̇ {NOISE['dq']:g} rad/s, "
        f"τ {NOISE['tau']:g} N m; torque limits: "
        + ("none" if all(x is None for x in out["torque"]["limits"]) else
           f"{out['torque']['limits']} (share at a limit {out['torque']['share_at_limit']})"),
        f"  {out['share_within_2se']:.0%} of {len(z)} base parameters within 2 SE of the truth "
        f"(largest |error| {out['max_abs_z']:.2f} SE); rigid-body ones "
        f"{out['share_within_2se_rigid']:.0%} of {int(rigid.sum())} (largest "
        f"{out['max_abs_z_rigid']:.2f} SE); cond(A) {res.fit.cond:.4g}; identify took "
        f"{seconds:.1f} s",
        "  held-out torque RMS [N m], moving joints: "
        + (" ".join(f"{x:.3g}" for x in vr) if vr else "-") + "; every sample (a joint stuck "
        "by dry friction included): "
        + " ".join(f"{x:.3g}" for x in out["validation_rms_all_rows"] or []),
        f"  Slotine-Li on {adapt}: RMS tracking error (all joints) from the vendor's model "
        f"{_fmt(v)} rad, from the identified {_fmt(i)} rad"
        + ("" if out["ratio_identified_to_vendor"] is None else
           f" (ratio {out['ratio_identified_to_vendor']:.3g})"),
    ])
    return out


def _fmt(x: float | None) -> str:
    return "-" if x is None else f"{x:.4g}"


def identification_study(name: str, robot: str, scenario: str,
                         adapt_scenario: str | None = None, chapter: str = CHAPTER) -> StudyFn:
    """Register the identification study ``name`` for ``robot``: the log from ``scenario``,
    Slotine-Li on ``adapt_scenario`` (default ``scenario``), in the report's ``chapter``."""

    def fn(folder: Path, runner: Runner) -> dict[str, Any]:
        return run_identification_study(folder, runner, name, robot, scenario, adapt_scenario,
                                        chapter=chapter)

    fn.__doc__ = f"Identification of {robot} from a noisy log of {scenario}; Slotine-Li from " \
                 "the vendor's and the identified model."
    return study(name, chapter)(fn)


identification_study("I-identify", "puma560", "puma-friction")
if vendor_available():  # panda-real's controllers need the vendor URDF
    identification_study("I-identify-panda-real", "panda_real", "panda-gaz-excitation",
                         "panda-real-excitation-friction", chapter="panda-real")
