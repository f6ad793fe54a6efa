"""The scenarios and sweeps of the two seeds: WFW report 91.044 (chapters 3–5, appendices B,
E, G, H) and Tar's chapter 4. Each names its section, figures and chapter.
"""

from __future__ import annotations

from bench.experiments.scenarios import REPORT_PAIR, chapter_note, scenario, sweep
from bench.robots.xy_table import VALUES as XY_VALUES
from bench.robots.xy_table import XY_GAMMA_INV

# --- chapter 3: the RT robot --------------------------------------------------------------
# The report's chapter-3 simulations are continuous-time (AT-Matlab). They are sampled here at
# 1 ms = the physics step, the closest to continuous time; `rt-equivalent-8ms` shows what the
# harness default of 8 ms does to the same loop.
# SVD tunings: the measured q̈ is one physics step old, and near the rests of the path (t = 1,
# 2, 3 s) σ_max(Ξ) ~ 1e-3 amplifies that lag; singular values below 3 are not inverted
# (measured: estimates then stay within 4 %; see controllers/svd.py).
_RT = {"robot": "rt_robot", "trajectory": "rt_pick_place", "duration": 3.0,
       "control_period": 0.001, "svd_atol": 3.0}

scenario("rt-equivalent", "91.044 §3.4.1", ("3.6", "3.7", "3.8", "3.9", "3.10"),
         "RT robot, plant = controller model, λ = 25, 0 % initial estimates",
         chapter="3", **_RT, variant="equivalent", **{"lambda": 25.0})
scenario("rt-motor", "91.044 §3.4.2", ("3.11", "3.12", "3.13", "3.14", "3.15"),
         "RT robot with unmodelled DC-motor dynamics (3.15), λ = 10, 100 % initial estimates",
         chapter="3", **_RT, variant="motor", theta0_fraction=1.0, **{"lambda": 10.0})
scenario("rt-motor-friction", "91.044 §3.4.3", ("3.16", "3.17", "3.18", "3.19", "3.20",
                                                "3.21", "3.22"),
         "RT robot with motor dynamics and Coulomb + viscous friction, λ = 10, 0 % estimates",
         chapter="3", **_RT, variant="motor_friction", **{"lambda": 10.0})
# App. B.1 prints the initial estimates of its λ figures (B.1-B.5) as θ̂0 = [1, 1, 1]ᵀ, absolute
# values, where the project starts §3.4.1 at 0 % (docs/claims_inventory.md D5): the second
# reading of claim C1.
scenario("rt-equivalent-b1", "91.044 §3.4.1, App. B.1 (θ̂0 = [1, 1, 1]ᵀ)", (),
         "rt-equivalent from App. B.1's absolute initial estimates θ̂0 = [1, 1, 1]ᵀ",
         chapter="3", **_RT, variant="equivalent", theta0=[1.0, 1.0, 1.0],
         **{"lambda": 25.0})
scenario("rt-equivalent-8ms", "91.044 §3.4.1 at T_s = 8 ms", (),
         "rt-equivalent sampled at the harness default 8 ms (not in the report)",
         chapter="3", **{**_RT, "control_period": 0.008}, variant="equivalent", **{"lambda": 25.0})

# Tar §4.5.2: a constant force/torque no controller models, for the integrating-feedback claim
# (T3). Chosen: F = 20 N, M = 10 N m, about a third of the RMS effort of rt-equivalent (65 N,
# 61 N m), large enough to leave a visible steady error with proportional feedback. Exact
# initial estimates, adaptation off: the disturbance is the only model error.
scenario("rt-disturbance", "Tar §4.5.2", (),
         "rt-equivalent with a constant unmodelled disturbance (F, M) = (20 N, 10 N m); exact "
         "parameters, adaptation off (isolates the integral action)",
         chapter="3", **{**_RT, "duration": 4.0}, variant="equivalent", disturbance=[20.0, 10.0],
         theta0_fraction=1.0, adapt=False, **{"lambda": 25.0})

# --- appendix B sweeps --------------------------------------------------------------------
sweep("B1-lambda", "rt-equivalent", "lambda", (10.0, 25.0, 50.0), ("kelly",),
      ("B.1", "B.2", "B.3", "B.4", "B.5"))
sweep("B1-theta0", "rt-equivalent", "theta0_fraction", (0.0, 0.5, 0.75), REPORT_PAIR,
      ("B.6", "B.7", "B.8", "B.9", "B.10"))
sweep("B1-gamma", "rt-equivalent", "gamma_inv", (50.0, 100.0, 200.0), REPORT_PAIR,
      ("B.11", "B.12", "B.13", "B.14", "B.15"))
sweep("B2-lambda", "rt-motor", "lambda", (10.0, 25.0, 50.0), ("kelly",),
      ("B.16", "B.17", "B.18", "B.19", "B.20"), theta0_fraction=0.0)
sweep("B2-theta0", "rt-motor", "theta0_fraction", (0.0, 1.0), REPORT_PAIR,
      ("B.21", "B.22", "B.23", "B.24", "B.25"))
# §3.4.3: "In appendix B.3 simulations are shown with 50 % friction compensation": the friction
# estimates θ̂4, θ̂5 start at 50 % of their true values, θ̂1-θ̂3 at 0 % as in §3.4.3 (the
# reading of docs/claims_inventory.md C13; the seed does not say "all at 50 %").
sweep("B3-friction", "rt-motor-friction", "theta0_fraction", ((0.0, 0.0, 0.0, 0.5, 0.5),),
      REPORT_PAIR, ("B.26", "B.27", "B.28", "B.29", "B.30", "B.31", "B.32"))

# --- chapter 4: XY-table simulations (§4.2, App. E) ---------------------------------------
# Continuous-time simulations in the report: sampled at 1 ms here. Feedback on the weighted
# mix W_m = 0.4 motor, W_e = 0.6 end effector (§4.2). Γ⁻¹ is tiny (van Gerwen), so the
# estimates must start at the true values (100 %): Kelly's whole input is Φθ̂.
_XY4 = {"robot": "xy_table", "duration": 4.0, "control_period": 0.001, "units": "native",
        "weight_ee": 0.6, "theta0_fraction": 1.0, "kv": 20.0, "kp": 100.0,
        "kd": [23.4e-2, 2.80e-2], "Lambda": 5.0, "lambda": 10.0}
scenario("xy-sim", "91.044 §4.3", ("4.3", "4.4", "4.5", "4.6", "4.7", "4.8"),
         "flexible XY-table, rigid controller model, §4.2 path as printed (a diagonal)",
         chapter="4", **_XY4, variant="flexible", trajectory="xy_diagonal_4")
# Which path Figs. 4.3-4.8 show cannot be decided (errata E5): every statement of §4.4 is
# checked on both readings; the circle's figures are ours, numbered 4.3c-4.8c.
scenario("xy-sim-circle", "91.044 §4.3 (errata E5)", ("4.3c", "4.4c", "4.5c", "4.6c", "4.7c",
                                                     "4.8c"),
         "xy-sim on the circle §4.2 meant (π/2 phase)",
         chapter="4", **_XY4, variant="flexible", trajectory="xy_circle_4")
scenario("xy-sim-rigid", "91.044 §4.3, rigid table", (),
         "rigid XY-table (screws on), §4.2 path as printed",
         chapter="4", **_XY4, variant="rigid", trajectory="xy_diagonal_4")
scenario("xy-sim-rigid-circle", "91.044 §4.3, rigid table (errata E5)", (),
         "rigid XY-table (screws on) on the circle §4.2 meant: the reference of the spring's "
         "effect (claims C4, C20) on the circle reading",
         chapter="4", **_XY4, variant="rigid", trajectory="xy_circle_4")
sweep("E1-lambda", "xy-sim", "lambda", (5.0, 10.0, 25.0), ("kelly",), ("E.1", "E.2"))
# App. E's λ choice on the circle reading (errata E5; claim C17), without figures of its own
sweep("E1-lambda-circle", "xy-sim-circle", "lambda", (5.0, 10.0, 25.0), ("kelly",), ())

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
chapter_note("5", """The report never prints chapter 5's adaptation gain Γ⁻¹. The project takes
§4.2's Γ⁻¹ = diag(2.5·10⁻⁷, 2.5·10⁻⁸, 0.1, 0.01), given in the native units of chapter 4 (kg m²,
kg m², N m, N m), and rescales it to §5.1's linear units (kg, kg, N, N) with the wheel radii:
Γ⁻¹_lin = Γ⁻¹ / (r_x⁴, r_y⁴, r_x², r_y²) (bench/robots/xy_table.py); each scenario's settings
line prints the values (Γ⁻¹). This is a choice of the project, not a value of the seed.""")
for _table, _figs in (("rigid", {"diagonal": ("5.1", "5.2", "5.3", "5.4", "5.5", "5.6"),
                                  "circle": ("5.7", "5.8", "5.9", "5.10", "5.11", "5.12")}),
                      ("flex", {"diagonal": ("5.13", "5.14", "5.15", "5.16", "5.17", "5.18"),
                                "circle": ("5.19", "5.20", "5.21", "5.22", "5.23", "5.24")})):
    for _path in ("diagonal", "circle"):
        _lam = 20.0 if _path == "diagonal" else 5.0
        _byc = ({} if _table == "rigid" else
                {"kelly": {"omega0": [3.5 * 2 * 3.141592653589793, _W_RIGID]},
                 "slotine_li": {"omega0": [2.5 * 2 * 3.141592653589793, _W_RIGID]}})
        scenario(f"xy-exp-{_table}-{_path}", f"91.044 §5.4.{1 if _table == 'rigid' else 2}",
                 _figs[_path],
                 f"{_table} XY-table experiment, {_path}, 8 ms, encoders + Kalman, λ = {_lam:g}",
                 chapter="5", by_controller=_byc, **_XY5,
                 variant="rigid" if _table == "rigid" else "flexible",
                 trajectory=f"xy_{_path}_5", omega0=_W_RIGID, **{"lambda": _lam})
for _path, _hfigs in (("diagonal", ("H.1", "H.2", "H.3", "H.4", "H.5", "H.6")),
                      ("circle", ("H.7", "H.8", "H.9", "H.10", "H.11", "H.12"))):
    scenario(f"xy-exp-rigid-{_path}-25", "91.044 App. H", _hfigs,
             f"rigid XY-table experiment, {_path}, 25 % initial estimates",
             chapter="5", **{**_XY5, "theta0_fraction": 0.25}, variant="rigid",
             trajectory=f"xy_{_path}_5", omega0=_W_RIGID,
             **{"lambda": 20.0 if _path == "diagonal" else 5.0})
sweep("G1-lambda", "xy-exp-rigid-diagonal", "lambda", (10.0, 20.0), ("kelly",), ("G.1", "G.2"))
sweep("E3-lambda", "xy-exp-rigid-circle", "lambda", (5.0, 10.0, 20.0), ("kelly",),
      ("E.3", "E.4"))

# --- Tar's SVD tuning: gain and truncation sweeps (seed 000 §4.4-4.5) ---------------------
sweep("T-svd-gamma", "rt-equivalent", "svd_gamma", (10.0, 50.0, 200.0),
      ("slotine_li_svd", "aid_svd"), (), chapter="tar", theta0_fraction=0.5)
# The truncation level is max(ε_rel σ_max, svd_atol) (controllers/svd.py): with the RT robot's
# svd_atol = 3 the relative thresholds below never decide it, so this sweep sets svd_atol = 0
# and the relative threshold alone truncates (no run diverges; measured).
sweep("T-svd-threshold", "rt-equivalent", "svd_threshold", (1e-4, 1e-3, 1e-2),
      ("slotine_li_svd", "aid_svd"), (), chapter="tar", theta0_fraction=0.5, svd_atol=0.0)

# --- sampling rate and the chattering-limit variants (claims C25, C45, C47) ---------------
# §5.5 / ch. 6 item 4: "a higher sample frequency will also result in a better tracking
# accuracy" (C45). T_s = 8, 4, 2 ms on the rigid diagonal; the Kalman gain from the discrete
# Riccati equation at every point, the 8-ms one included, since the report's fixed gains (App. F)
# were designed for 8 ms only (bench/sim/observers.py). The chattering-limit variants of C25 and
# C47 are runs of the study (bench/studies/tuning.py, CHATTER_VARIANTS), not sweeps.
sweep("S-control-period", "xy-exp-rigid-diagonal", "control_period", (0.008, 0.004, 0.002),
      REPORT_PAIR, (), chapter="5", kalman_gain="dare")

# --- observer, adaptation off and exact estimates, for the new metrics (claims C18, C23, C29,
# T8) ----------------------------------------------------------------------------------------
# §4.4 and §5.4.1 (C18, C29): "the inputs of both controllers are similar, the reason must be
# found in the adaptation": the same runs with the adaptation off (θ̂ fixed at its start), both
# readings of §4.2's path (errata E5) in chapter 4 and the rigid diagonal in chapter 5.
sweep("adapt-off-sim", "xy-sim", "adapt", (False,), REPORT_PAIR, ())
sweep("adapt-off-sim-circle", "xy-sim-circle", "adapt", (False,), REPORT_PAIR, ())
sweep("adapt-off-exp-diagonal", "xy-exp-rigid-diagonal", "adapt", (False,), REPORT_PAIR, ())
# §5.2 (C23): "the above effects [of numerical differentiation] can be reduced by using a
# Kalman observer": the rigid diagonal with the velocity from a filtered difference of the
# encoder readings (its default 30 Hz cut-off) in place of the Kalman observer.
sweep("observer-exp-diagonal", "xy-exp-rigid-diagonal", "observer", ("filtered_difference",),
      REPORT_PAIR, ())
# Tar §4.5.1 (T8): "in the case of exact parameter estimation r → 0" (as t → ∞): rt-equivalent
# from the exact estimates (100 %) against the improper start of T1 (50 %), the Slotine-Li laws.
sweep("T-exact-theta0", "rt-equivalent", "theta0_fraction", (0.5, 1.0),
      ("slotine_li", "slotine_li_svd"), (), chapter="tar")

# --- new sweeps for unchecked statements: feedback weight, adaptation gain, ω0, ideal sensing,
# short path, disturbance with adaptation (claims C8, C15, C16, C37, C38, C43, C51, T11) ------
# Each is a sweep, not a scenario, so that it runs only the controllers its claim names.
# §4.2 (C15): "when using only end-effector feedback, instability could occur"; W_e = 0.6 is
# the report's setting, 1.0 end-effector feedback only.
sweep("C15-weight-ee", "xy-sim", "weight_ee", (0.6, 1.0), REPORT_PAIR, ())
# §4.2 (C16): "the adaptation process must be slower than the control process to avoid
# instabilities": §4.2's Γ⁻¹ (native units) × 1, × 10², × 10⁴.
sweep("C16-gamma-sim", "xy-sim", "gamma_inv",
      ((2.5e-7, 2.5e-8, 0.1, 0.01), (2.5e-5, 2.5e-6, 10.0, 1.0), (2.5e-3, 2.5e-4, 1000.0, 100.0)),
      REPORT_PAIR, ())
# §5.4.2 (C37): "the choice of the adaptation gain matrix is not important as long as the
# adaptation process is slower": chapter 5's Γ⁻¹ (§4.2's, rescaled to linear units like the
# robot's default, bench/robots/xy_table.py) × 0.5, × 1, × 2 on the flexible diagonal.
_G5 = [float(g) / s for g, s in zip(XY_GAMMA_INV, (XY_VALUES.r_x**4, XY_VALUES.r_y**4,
                                                   XY_VALUES.r_x**2, XY_VALUES.r_y**2),
                                     strict=True)]
sweep("C37-gamma-flex", "xy-exp-flex-diagonal", "gamma_inv",
      tuple(tuple(f * g for g in _G5) for f in (0.5, 1.0, 2.0)), REPORT_PAIR, ())
# §5.4.2 (C38): the x difference "because the chosen eigenfrequency of the controller of
# R.Kelly is larger": both controllers at Slotine-Li's ω0x = 2.5·2π (ω0y = 4·2π as before).
sweep("C38-equal-omega0", "xy-exp-flex-diagonal", "omega0",
      ((2.5 * 2 * 3.141592653589793, _W_RIGID),),
      REPORT_PAIR, ())
# §5.5 / ch. 6 (C43): the fluctuations remaining after convergence are "caused by the
# unmodelled dynamics and the measurement noise": the rigid diagonal with ideal sensing (true
# state, no encoder quantisation, no observer), no input delay, no motor dynamics and no
# harmonic friction. The 8-ms sampling and §5.1's model values stay.
sweep("C43-ideal-exp-diagonal", "xy-exp-rigid-diagonal", "observer", ("ideal",), REPORT_PAIR,
      (), acceleration="engine", input_delay=0, motor_dynamics=False, harmonic_friction=0.0)
# App. H (C51): "errors in the speed estimation have greater influence on the estimation of
# the parameters, in case of Slotine-Li": the 25 % diagonal with ideal sensing only.
sweep("C51-ideal-exp-diagonal-25", "xy-exp-rigid-diagonal-25", "observer", ("ideal",),
      REPORT_PAIR, (), acceleration="engine")
# §3.2 (C8): van Gerwen's shorter path, the 0-1 s segment then r_d = 1 m, φ_d = π/2 held to
# 1.4 s: "because the parameters didn't converge at this time interval, the desired trajectory
# was enlarged".
sweep("C8-short-path", "rt-equivalent", "duration", (1.4,), REPORT_PAIR, (),
      trajectory="rt_pick_place_short")
# Tar §4.5.3 (T11): the controllers assume the system is not "under permanent effects of
# external perturbations": rt-disturbance with the adaptation on, from the exact estimates,
# without and with the disturbance (F, M) = (20 N, 10 N m).
sweep("T11-disturbance-adapt", "rt-disturbance", "disturbance", ((0.0, 0.0), (20.0, 10.0)),
      ("kelly", "slotine_li", "slotine_li_svd", "aid", "aid_svd"), (), chapter="tar",
      adapt=True)

# --- the differencing interval of the speed estimate (claim C24) -----------------------------
# §5.2 (C24): numerical differentiation magnifies the measurement (quantisation) errors by
# 1/interval and lags half an interval, "from this we can conclude that there is an optimal
# time interval". The project's difference (bench/sim/observers.py, FilteredDifference) has one
# sample's interval and a first-order lag of cut-off f_c, whose delay T_s(1 − α)/α
# (α = 1 − exp(−2π f_c T_s)) plus the difference's T_s/2 equals the half-interval delay k T_s/2
# of a k-sample difference at f_c ≈ 20, 10, 5 Hz for k = 2, 4, 8 (8.6, 16.2, 32 ms against 8,
# 16, 32 ms at T_s = 8 ms); 1e4 Hz is the plain one-sample difference (α = 1 to machine
# precision, k = 1). Kelly only, on the rigid diagonal, shortened to 2 s.
sweep("C24-diff-interval", "xy-exp-rigid-diagonal", "diff_cutoff", (1e4, 20.0, 10.0, 5.0),
      ("kelly",), (), observer="filtered_difference", duration=2.0)

# --- the last model statements (claims C44, T13) ---------------------------------------------
# §5.5 / ch. 6 (C44): "if a better model is used, a better tracking accuracy will be achieved":
# the rigid diagonal with the controller model extended by the harmonic-friction columns
# sign(q̇) sin φ of x and y (θ5, θ6 = a W0, estimated from 0 with the Coulomb gain of their
# axis; bench/robots/xy_table.py, key xy_table.harmonic_model), against the plain model.
sweep("C44-harmonic-model", "xy-exp-rigid-diagonal", "harmonic_model", (True,), REPORT_PAIR, ())

# --- Stribeck friction on the RT robot (claim T13) ---------------------------------------------
# Tar §4.5.3: friction "cannot be separated into a single array". rt-motor-friction with a
# Stribeck level on its Coulomb friction, F_s/F_c = 1.5, v_s = 0.05 m/s (chosen before the
# runs, mjcf/rt_robot/README.md), against the plain plant; the controllers keep their linear
# Coulomb + viscous columns θ4, θ5.
sweep("T13-stribeck", "rt-motor-friction", "stribeck", ((1.5, 0.05),), REPORT_PAIR, ())
