"""The XY table's scenarios and sweeps, as plain declarations (:class:`~bench.robots.base.ScenarioDecl`,
:class:`~bench.robots.base.SweepDecl`, :class:`~bench.robots.base.ChapterNote`) that
:meth:`bench.robots.xy_table.XYTable.declarations` returns: report 91.044 chapter 4 (§4.2–4.4,
App. E), chapter 5 (§5.4, App. G, H) and the drive effects of a real belt table (not in the
report). Each names its section, figures and chapter; :mod:`bench.experiments.scenarios`
registers them.
"""

from __future__ import annotations

from bench.robots.base import REPORT_PAIR, ChapterNote, Declaration, ScenarioDecl, SweepDecl
from bench.robots.xy_table_values import VALUES as XY_VALUES
from bench.robots.xy_table_values import XY_GAMMA_INV

sc, sw = ScenarioDecl.of, SweepDecl.of

# --- drive effects of a real belt table (not in the report; mjcf/xy_table/README.md) ------
# Each effect at 0, ½, 1, 2 times its chosen value on the chapter-5 rigid runs, for the
# fluctuation claim of §4.4/§5.4 and the λ of App. G. The belt mode (150-260 Hz) needs a finer
# physics step than 1 ms (bench/robots/xy_table_drive.py), so that sweep runs at 0.2 ms, its
# value 0 included.
DRIVE_EFFECTS: tuple[Declaration, ...] = tuple(
    sw(f"X-{key.replace('_', '-')}-{path}", f"xy-exp-rigid-{path}", f"xy_table.{key}",
       (0.0, 0.5, 1.0, 2.0), REPORT_PAIR, (), chapter="5", **extra)
    for path in ("diagonal", "circle")
    for key, extra in (("backlash", {}), ("carriage_friction", {}),
                       ("belt_compliance", {"physics_dt": 0.0002})))

# --- chapter 4: XY-table simulations (§4.2, App. E) ---------------------------------------
# Continuous-time simulations in the report: sampled at 1 ms here. Feedback on the weighted
# mix W_m = 0.4 motor, W_e = 0.6 end effector (§4.2). Γ⁻¹ is tiny (van Gerwen), so the
# estimates must start at the true values (100 %): Kelly's whole input is Φθ̂.
# Physics: RK4 at 0.25 ms, the friction's time constant fixed at the scene's 2 ms (engine
# notes M3): the cheapest converged setting (every claim metric < 1 % on halving; the scene's
# implicitfast at 1 ms moved them by ×1.9; docs/convergence.md).
_XY4 = {"robot": "xy_table", "duration": 4.0, "control_period": 0.001, "units": "native",
        "integrator": "rk4", "physics_dt": 0.00025,
        "weight_ee": 0.6, "theta0_fraction": 1.0, "kv": 20.0, "kp": 100.0,
        "kd": [23.4e-2, 2.80e-2], "Lambda": 5.0, "lambda": 10.0}
CHAPTER_4: tuple[Declaration, ...] = (
    sc("xy-sim", "91.044 §4.3", ("4.3", "4.4", "4.5", "4.6", "4.7", "4.8"),
       "flexible XY-table, rigid controller model, §4.2 path as printed (a diagonal)",
       chapter="4", **_XY4, variant="flexible", trajectory="xy_diagonal_4"),
    # Which path Figs. 4.3-4.8 show cannot be decided (errata E5): every statement of §4.4 is
    # checked on both readings; the circle's figures are ours, numbered 4.3c-4.8c.
    sc("xy-sim-circle", "91.044 §4.3 (errata E5)", ("4.3c", "4.4c", "4.5c", "4.6c", "4.7c",
                                                   "4.8c"),
       "xy-sim on the circle §4.2 meant (π/2 phase)",
       chapter="4", **_XY4, variant="flexible", trajectory="xy_circle_4"),
    sc("xy-sim-rigid", "91.044 §4.3, rigid table", (),
       "rigid XY-table (screws on), §4.2 path as printed",
       chapter="4", **_XY4, variant="rigid", trajectory="xy_diagonal_4"),
    sc("xy-sim-rigid-circle", "91.044 §4.3, rigid table (errata E5)", (),
       "rigid XY-table (screws on) on the circle §4.2 meant: the reference of the spring's "
       "effect (claims C4, C20) on the circle reading",
       chapter="4", **_XY4, variant="rigid", trajectory="xy_circle_4"),
    # §4.2's Slotine-Li gains are inconsistent (inventory D8): with van Gerwen's convention
    # K_d = Δ_d = 2βω₀θ = diag(4.68, 0.56)·10⁻² gives the printed Λ = K_d⁻¹Δ_p = 5; the printed
    # K_d equals Δ_p. Both readings of the path with these consistent gains, for claim C4's
    # "consistent §4.2 gains" reading (V5b, docs/readings.md); Kelly's gains are unchanged.
    sc("xy-sim-kd-consistent", "91.044 §4.3 (inventory D8)", (),
       "xy-sim with the consistent §4.2 gains K_d = diag(4.68, 0.56)·10⁻² (van Gerwen)",
       chapter="4", **{**_XY4, "kd": [4.68e-2, 0.56e-2]}, variant="flexible",
       trajectory="xy_diagonal_4"),
    sc("xy-sim-circle-kd-consistent", "91.044 §4.3 (inventory D8, errata E5)", (),
       "xy-sim-circle with the consistent §4.2 gains K_d = diag(4.68, 0.56)·10⁻² (van Gerwen)",
       chapter="4", **{**_XY4, "kd": [4.68e-2, 0.56e-2]}, variant="flexible",
       trajectory="xy_circle_4"),
    sw("E1-lambda", "xy-sim", "lambda", (5.0, 10.0, 25.0), ("kelly",), ("E.1", "E.2")),
    # App. E's λ choice on the circle reading (errata E5; claim C17), without figures of its own
    sw("E1-lambda-circle", "xy-sim-circle", "lambda", (5.0, 10.0, 25.0), ("kelly",), ()),
)

# --- chapter 5: XY-table "experiments" (§5.4, App. G, H) ----------------------------------
# 8 ms sampling, motor encoders only (2000 counts/rev: a 500-line encoder read in quadrature,
# chosen), Kalman observer with the report's gains (App. F) predicting one sample ahead, the
# input applied from the next sample, motor/amplifier lag and harmonic friction (§5.3). The
# controller model is the linear one of §5.1 (θ = 46.5 kg, 4.3 kg, 50 N, 15 N), which is not
# the plant's (46.5 kg, 4.3 kg, 56.4 N, 2.48 N); the estimates start at the model values.
_XY5 = {"robot": "xy_table", "duration": 5.0, "control_period": 0.008, "units": "linear",
        "observer": "kalman", "kalman_gain": "report", "input_delay": 1,
        "encoder_counts": 2000, "motor_dynamics": True, "harmonic_friction": 0.2,
        "acceleration": "observer", "theta0_fraction": 1.0, "beta": 0.7}
_W_RIGID = 4.0 * 2 * 3.141592653589793
NOTE_5 = ChapterNote("5", """The report never prints chapter 5's adaptation gain Γ⁻¹. The project
takes §4.2's Γ⁻¹ = diag(2.5·10⁻⁷, 2.5·10⁻⁸, 0.1, 0.01), given in the native units of chapter 4 (kg
m², kg m², N m, N m), and rescales it to §5.1's linear units (kg, kg, N, N) with the wheel radii:
Γ⁻¹_lin = Γ⁻¹ / (r_x⁴, r_y⁴, r_x², r_y²) (bench/robots/xy_table.py); each scenario's settings
line prints the values (Γ⁻¹). This is a choice of the project, not a value of WFW 91.044.""")


def _experiments() -> list[Declaration]:
    """§5.4's four experiments (rigid/flexible × diagonal/circle) and App. H's 25 % starts."""
    out: list[Declaration] = []
    for table, figs in (("rigid", {"diagonal": ("5.1", "5.2", "5.3", "5.4", "5.5", "5.6"),
                                   "circle": ("5.7", "5.8", "5.9", "5.10", "5.11", "5.12")}),
                        ("flex", {"diagonal": ("5.13", "5.14", "5.15", "5.16", "5.17", "5.18"),
                                  "circle": ("5.19", "5.20", "5.21", "5.22", "5.23", "5.24")})):
        for path in ("diagonal", "circle"):
            lam = 20.0 if path == "diagonal" else 5.0
            byc = ({} if table == "rigid" else
                   {"kelly": {"omega0": [3.5 * 2 * 3.141592653589793, _W_RIGID]},
                    "slotine_li": {"omega0": [2.5 * 2 * 3.141592653589793, _W_RIGID]}})
            out.append(ScenarioDecl.of(
                f"xy-exp-{table}-{path}", f"91.044 §5.4.{1 if table == 'rigid' else 2}",
                figs[path],
                f"{table} XY-table experiment, {path}, 8 ms, encoders + Kalman, λ = {lam:g}",
                chapter="5", by_controller=byc, **_XY5,
                variant="rigid" if table == "rigid" else "flexible",
                trajectory=f"xy_{path}_5", omega0=_W_RIGID, **{"lambda": lam}))
    for path, hfigs in (("diagonal", ("H.1", "H.2", "H.3", "H.4", "H.5", "H.6")),
                        ("circle", ("H.7", "H.8", "H.9", "H.10", "H.11", "H.12"))):
        out.append(ScenarioDecl.of(
            f"xy-exp-rigid-{path}-25", "91.044 App. H", hfigs,
            f"rigid XY-table experiment, {path}, 25 % initial estimates",
            chapter="5", **{**_XY5, "theta0_fraction": 0.25}, variant="rigid",
            trajectory=f"xy_{path}_5", omega0=_W_RIGID,
            **{"lambda": 20.0 if path == "diagonal" else 5.0}))
    return out


# chapter 5's Γ⁻¹: §4.2's, rescaled to linear units like the robot's default
# (bench/robots/xy_table.py), the base of the C37 sweep
_G5 = [float(g) / s for g, s in zip(XY_GAMMA_INV, (XY_VALUES.r_x**4, XY_VALUES.r_y**4,
                                                   XY_VALUES.r_x**2, XY_VALUES.r_y**2),
                                     strict=True)]

CHAPTER_5_SWEEPS: tuple[Declaration, ...] = (
    sw("G1-lambda", "xy-exp-rigid-diagonal", "lambda", (10.0, 20.0), ("kelly",), ("G.1", "G.2")),
    sw("E3-lambda", "xy-exp-rigid-circle", "lambda", (5.0, 10.0, 20.0), ("kelly",),
       ("E.3", "E.4")),

    # --- sampling rate and the chattering-limit variants (claims C25, C45, C47) ---------------
    # §5.5 / ch. 6 item 4: "a higher sample frequency will also result in a better tracking
    # accuracy" (C45). T_s = 8, 4, 2 ms on the rigid diagonal; the Kalman gain from the discrete
    # Riccati equation at every point, the 8-ms one included, since the report's fixed gains (App. F)
    # were designed for 8 ms only (bench/sim/observers.py). The chattering-limit variants of C25 and
    # C47 are runs of the study (bench/studies/tuning.py, CHATTER_VARIANTS), not sweeps.
    sw("S-control-period", "xy-exp-rigid-diagonal", "control_period", (0.008, 0.004, 0.002),
       REPORT_PAIR, (), chapter="5", kalman_gain="dare"),

    # --- observer, adaptation off and exact estimates, for the new metrics (claims C18, C23, C29,
    # T8) ----------------------------------------------------------------------------------------
    # §4.4 and §5.4.1 (C18, C29): "the inputs of both controllers are similar, the reason must be
    # found in the adaptation": the same runs with the adaptation off (θ̂ fixed at its start), both
    # readings of §4.2's path (errata E5) in chapter 4 and the rigid diagonal in chapter 5.
    sw("adapt-off-sim", "xy-sim", "adapt", (False,), REPORT_PAIR, ()),
    sw("adapt-off-sim-circle", "xy-sim-circle", "adapt", (False,), REPORT_PAIR, ()),
    sw("adapt-off-exp-diagonal", "xy-exp-rigid-diagonal", "adapt", (False,), REPORT_PAIR, ()),
    # §5.2 (C23): "the above effects [of numerical differentiation] can be reduced by using a
    # Kalman observer": the rigid diagonal with the velocity from a filtered difference of the
    # encoder readings (its default 30 Hz cut-off) in place of the Kalman observer.
    sw("observer-exp-diagonal", "xy-exp-rigid-diagonal", "observer", ("filtered_difference",),
       REPORT_PAIR, ()),


    # --- new sweeps for unchecked statements: feedback weight, adaptation gain, ω0, ideal sensing,
    # short path, disturbance with adaptation (claims C8, C15, C16, C37, C38, C43, C51, T11) ------
    # Each is a sweep, not a scenario, so that it runs only the controllers its claim names.
    # §4.2 (C15): "when using only end-effector feedback, instability could occur"; W_e = 0.6 is
    # the report's setting, 1.0 end-effector feedback only.
    sw("C15-weight-ee", "xy-sim", "weight_ee", (0.6, 1.0), REPORT_PAIR, ()),
    # §4.2 (C16): "the adaptation process must be slower than the control process to avoid
    # instabilities": §4.2's Γ⁻¹ (native units) × 1, × 10², × 10⁴.
    sw("C16-gamma-sim", "xy-sim", "gamma_inv",
       ((2.5e-7, 2.5e-8, 0.1, 0.01), (2.5e-5, 2.5e-6, 10.0, 1.0), (2.5e-3, 2.5e-4, 1000.0, 100.0)),
       REPORT_PAIR, ()),
    # §5.4.2 (C37): "the choice of the adaptation gain matrix is not important as long as the
    # adaptation process is slower": chapter 5's Γ⁻¹ (§4.2's, rescaled to linear units like the
    # robot's default, bench/robots/xy_table.py) × 0.5, × 1, × 2 on the flexible diagonal.
    sw("C37-gamma-flex", "xy-exp-flex-diagonal", "gamma_inv",
       tuple(tuple(f * g for g in _G5) for f in (0.5, 1.0, 2.0)), REPORT_PAIR, ()),
    # §5.4.2 (C38): the x difference "because the chosen eigenfrequency of the controller of
    # R.Kelly is larger": both controllers at Slotine-Li's ω0x = 2.5·2π (ω0y = 4·2π as before).
    sw("C38-equal-omega0", "xy-exp-flex-diagonal", "omega0",
       ((2.5 * 2 * 3.141592653589793, _W_RIGID),),
       REPORT_PAIR, ()),
    # §5.5 / ch. 6 (C43): the fluctuations remaining after convergence are "caused by the
    # unmodelled dynamics and the measurement noise": the rigid diagonal with ideal sensing (true
    # state, no encoder quantisation, no observer), no input delay, no motor dynamics and no
    # harmonic friction. The 8-ms sampling and §5.1's model values stay.
    sw("C43-ideal-exp-diagonal", "xy-exp-rigid-diagonal", "observer", ("ideal",), REPORT_PAIR,
       (), acceleration="engine", input_delay=0, motor_dynamics=False, harmonic_friction=0.0),
    # App. H (C51): "errors in the speed estimation have greater influence on the estimation of
    # the parameters, in case of Slotine-Li": the 25 % diagonal with ideal sensing only.
    sw("C51-ideal-exp-diagonal-25", "xy-exp-rigid-diagonal-25", "observer", ("ideal",),
       REPORT_PAIR, (), acceleration="engine"),

    # --- the differencing interval of the speed estimate (claim C24) -----------------------------
    # §5.2 (C24): numerical differentiation magnifies the measurement (quantisation) errors by
    # 1/interval and lags half an interval, "from this we can conclude that there is an optimal
    # time interval". The project's difference (bench/sim/observers.py, FilteredDifference) has one
    # sample's interval and a first-order lag of cut-off f_c, whose delay T_s(1 − α)/α
    # (α = 1 − exp(−2π f_c T_s)) plus the difference's T_s/2 equals the half-interval delay k T_s/2
    # of a k-sample difference at f_c ≈ 20, 10, 5 Hz for k = 2, 4, 8 (8.6, 16.2, 32 ms against 8,
    # 16, 32 ms at T_s = 8 ms); 1e4 Hz is the plain one-sample difference (α = 1 to machine
    # precision, k = 1). Kelly only, on the rigid diagonal, shortened to 2 s.
    sw("C24-diff-interval", "xy-exp-rigid-diagonal", "diff_cutoff", (1e4, 20.0, 10.0, 5.0),
       ("kelly",), (), observer="filtered_difference", duration=2.0),

    # --- the last model statements (claims C44, T13) ---------------------------------------------
    # §5.5 / ch. 6 (C44): "if a better model is used, a better tracking accuracy will be achieved":
    # the rigid diagonal with the controller model extended by the harmonic-friction columns
    # sign(q̇) sin φ of x and y (θ5, θ6 = a W0, estimated from 0 with the Coulomb gain of their
    # axis; bench/robots/xy_table.py, key xy_table.harmonic_model), against the plain model.
    sw("C44-harmonic-model", "xy-exp-rigid-diagonal", "harmonic_model", (True,), REPORT_PAIR, ()),
)
# --- explanations as experiments: the unprinted set-up choices the explanations of
# claims C4, C5a, C19, C27, C30, C31, C34, C40 and C52 may blame, each switched so that the
# claim's own check can be measured again on its runs (``[[claim.experiments]]`` in
# bench/data/claims.toml, bench/evaluation/evidence.py). None is a value of WFW 91.044.
# Chapter 5 prints no Γ⁻¹ (NOTE_5): §4.2's rescaled one × 0.1 and × 10 on the rigid runs.
_G5X = tuple(tuple(f * g for g in _G5) for f in (0.1, 10.0))
#: the plant's θ in §5.1's linear units (kg, kg, N, N; bench/robots/xy_table.py theta_true):
#: the model's θ̂3(0) = 50 N and θ̂4(0) = 15 N against the plant's 56.4 N and 2.48 N
_THETA_PLANT = (46.5, 4.3, 56.387, 2.4785)
# θ̂2's Γ⁻¹ of §4.2 (2.5·10⁻⁸ kg⁻¹ m⁻²) lets θ̂2 move at most a few per cent in 4 s: × 10², × 10⁴
_G4_2 = ((2.5e-7, 2.5e-6, 0.1, 0.01), (2.5e-7, 2.5e-4, 0.1, 0.01))
EXPERIMENTS: tuple[Declaration, ...] = (
    *(sw(f"G5-gamma-{sc_}", f"xy-exp-{sc_}", "gamma_inv", _G5X, REPORT_PAIR, ())
      for sc_ in ("rigid-diagonal", "rigid-circle", "rigid-circle-25")),
    *(sw(f"G5-theta0-{sc_}", f"xy-exp-{sc_}", "theta0", (_THETA_PLANT,), REPORT_PAIR, ())
      for sc_ in ("rigid-diagonal", "rigid-circle")),
    # App. G's λ choice (C27, C30, C31) with the two set-up choices switched, Kelly only
    sw("G1-lambda-gamma-x10", "xy-exp-rigid-diagonal", "lambda", (10.0, 20.0), ("kelly",), (),
       gamma_inv=_G5X[1]),
    sw("G1-lambda-theta0-plant", "xy-exp-rigid-diagonal", "lambda", (10.0, 20.0), ("kelly",), (),
       theta0=_THETA_PLANT),
    sw("E3-lambda-gamma-x10", "xy-exp-rigid-circle", "lambda", (5.0, 10.0, 20.0), ("kelly",), (),
       gamma_inv=_G5X[1]),
    sw("E3-lambda-theta0-plant", "xy-exp-rigid-circle", "lambda", (5.0, 10.0, 20.0), ("kelly",),
       (), theta0=_THETA_PLANT),
    # θ̂2's detectability in chapter 4 (C4, C19): θ̂2's Γ⁻¹ × 10², × 10⁴, both path readings
    sw("C4-gamma2-sim", "xy-sim", "gamma_inv", _G4_2, REPORT_PAIR, ()),
    sw("C4-gamma2-sim-circle", "xy-sim-circle", "gamma_inv", _G4_2, REPORT_PAIR, ()),
)
#: every declaration of the XY table, in the order of the registries
DECLARATIONS: tuple[Declaration, ...] = (*DRIVE_EFFECTS, *CHAPTER_4, NOTE_5, *_experiments(),
                                         *CHAPTER_5_SWEEPS, *EXPERIMENTS)
del sc, sw
