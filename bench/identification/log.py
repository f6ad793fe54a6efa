"""A log of joint positions, velocities and torques for identification (:class:`Log`).

Two sources (``docs/identification.md``):

- **CSV** with a header row naming the columns ``t, q1..qn, dq1..dqn, tau1..taun`` (any
  order, other columns ignored; SI units: s, rad or m, rad/s or m/s, N m or N; the torque
  **link-side**, i.e. what the joint delivers to the link, as a joint torque sensor measures
  it); the timestamps strictly increasing but not necessarily evenly spaced;
- a stored run of the benchmark (``.npz``, :mod:`bench.results.npz`): ``t``, ``q``, ``qd``
  and ``tau`` (the torque applied, which for an arm's ideal torque motors is the link-side
  torque; a motor lag or a torque limit between controller and joint is not: see the
  module :mod:`bench.identification.processing`).

Every check failure is one line naming the file and what is wrong (:class:`LogError`).
"""

from __future__ import annotations

import csv
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from bench.errors import ConfigError

Array = NDArray[np.float64]
_COL = re.compile(r"^(q|dq|tau)(\d+)$")


class LogError(ConfigError):
    """A log that cannot be identified from (missing columns, bad timestamps, NaN, ...)."""


@dataclass(frozen=True)
class Log:
    """Samples of one robot's joints (each array T × n, ``t`` (T,)).

    Attributes:
        t: sample times [s], strictly increasing.
        q: joint positions [rad, m].
        dq: joint velocities [rad/s, m/s].
        tau: link-side joint torques [N m, N].
        source: the file it came from (for messages).
    """

    t: Array
    q: Array
    dq: Array
    tau: Array
    source: str = "log"

    def __post_init__(self) -> None:
        name = self.source
        t = np.asarray(self.t, dtype=float)
        if t.ndim != 1 or t.size < 3:
            raise LogError(f"{name}: need at least 3 samples, got {t.size}")
        for label, a in (("q", self.q), ("dq", self.dq), ("tau", self.tau)):
            a = np.asarray(a)
            if a.ndim != 2 or a.shape[0] != t.size:
                raise LogError(f"{name}: {label} has shape {a.shape}, expected ({t.size}, n)")
        n = {np.shape(a)[1] for a in (self.q, self.dq, self.tau)}
        if len(n) != 1:
            raise LogError(f"{name}: q, dq and tau have different numbers of joints {sorted(n)}")
        for label, a in (("t", t), ("q", self.q), ("dq", self.dq), ("tau", self.tau)):
            bad = ~np.isfinite(np.asarray(a, dtype=float))
            if bad.any():
                row = int(np.argwhere(bad)[0][0])
                raise LogError(f"{name}: {label} is not finite (NaN or inf) at sample {row} "
                               f"(t = {t[row]:g} s)")
        dt = np.diff(t)
        if np.any(dt <= 0.0):
            k = int(np.argmax(dt <= 0.0))
            raise LogError(f"{name}: t is not strictly increasing at sample {k + 1} "
                           f"(t = {t[k]:g} s, then {t[k + 1]:g} s)")

    @property
    def n(self) -> int:
        """Number of joints."""
        return int(np.shape(self.q)[1])

    @property
    def duration(self) -> float:
        """Time spanned [s]."""
        return float(self.t[-1] - self.t[0])

    def check_joints(self, n: int, robot: str) -> None:
        """Raise :class:`LogError` unless the log has ``n`` joints (those of ``robot``)."""
        if self.n != n:
            raise LogError(f"{self.source}: the log has {self.n} joints, robot {robot} has {n}")

    def split(self, fraction: float) -> tuple[Log, Log]:
        """The first ``1 - fraction`` of the samples (for estimation) and the last
        ``fraction`` (held out for validation), ``0 < fraction < 1``."""
        if not 0.0 < fraction < 1.0:
            raise LogError(f"--validate={fraction!r}: expected a fraction in (0, 1)")
        k = round(len(self.t) * (1.0 - fraction))
        if k < 3 or len(self.t) - k < 3:
            raise LogError(f"{self.source}: --validate {fraction:g} leaves fewer than 3 samples "
                           "on one side")
        cut = [slice(None, k), slice(k, None)]
        return tuple(Log(self.t[s], self.q[s], self.dq[s], self.tau[s],  # type: ignore[return-value]
                         f"{self.source}[{w}]") for s, w in zip(cut, ("fit", "held out"),
                                                                strict=True))


def read_csv(path: str | Path) -> Log:
    """A :class:`Log` from a CSV file with a header ``t, q1..qn, dq1..dqn, tau1..taun``.

    Raises:
        LogError: unreadable numbers, a missing column (``t``, or one of q/dq/tau for a joint
            another of them has), gaps in the joint numbers, or the checks of :class:`Log`.
    """
    p = Path(path)
    try:
        with p.open(newline="", encoding="utf-8") as f:
            rows = list(csv.reader(f))
    except UnicodeDecodeError as exc:
        raise LogError(f"{p}: not a text CSV file (byte {exc.start} is not UTF-8)") from None
    except csv.Error as exc:
        raise LogError(f"{p}: not a CSV file ({exc})") from None
    if not rows:
        raise LogError(f"{p}: empty file (expected a header t, q1..qn, dq1..dqn, tau1..taun)")
    header = [h.strip() for h in rows[0]]
    if "t" not in header:
        raise LogError(f"{p}: no column 't' in the header {header[:8]}")
    joints: dict[str, dict[int, int]] = {"q": {}, "dq": {}, "tau": {}}
    for c, h in enumerate(header):
        m = _COL.match(h)
        if m:
            joints[m.group(1)][int(m.group(2))] = c
    n = max((max(d) for d in joints.values() if d), default=0)
    if n == 0:
        raise LogError(f"{p}: no joint columns q1.., dq1.., tau1.. in the header")
    for kind, d in joints.items():
        missing = [f"{kind}{i}" for i in range(1, n + 1) if i not in d]
        if missing:
            raise LogError(f"{p}: missing column(s) {', '.join(missing)} (the log has joints "
                           f"1..{n})")
    body = [r for r in rows[1:] if r and any(x.strip() for x in r)]
    if not body:
        raise LogError(f"{p}: a header and no samples")
    try:
        data = np.array([[float(x) for x in r] for r in body], dtype=float)
    except ValueError as exc:
        raise LogError(f"{p}: not a number: {exc}") from None
    if data.ndim != 2 or data.shape[1] != len(header):
        raise LogError(f"{p}: every row must have {len(header)} values (the header's)")

    def cols(kind: str) -> Array:
        return data[:, [joints[kind][i] for i in range(1, n + 1)]]

    return Log(data[:, header.index("t")], cols("q"), cols("dq"), cols("tau"), str(p))


def write_csv(path: str | Path, log: Log) -> None:
    """Write a log in the CSV layout :func:`read_csv` reads (full float precision)."""
    n = log.n
    header = ["t", *(f"q{i}" for i in range(1, n + 1)), *(f"dq{i}" for i in range(1, n + 1)),
              *(f"tau{i}" for i in range(1, n + 1))]
    data = np.column_stack([log.t, log.q, log.dq, log.tau])
    np.savetxt(path, data, delimiter=",", header=",".join(header), comments="", fmt="%.17g")


def read_npz(path: str | Path) -> Log:
    """A :class:`Log` from a stored run (``t``, ``q``, ``qd``, ``tau``).

    Raises:
        LogError: a field missing, or the checks of :class:`Log`.
    """
    from bench.results.npz import load_run

    p = Path(path)
    try:
        run = load_run(p)
    except (KeyError, ValueError) as exc:
        raise LogError(f"{p}: not a stored run of the benchmark ({exc})") from None
    missing = [k for k in ("t", "q", "qd", "tau") if k not in run]
    if missing:
        raise LogError(f"{p}: not a stored run (missing {', '.join(missing)})")
    return Log(run["t"], run["q"], run["qd"], run["tau"], str(p))


def read_log(path: str | Path) -> Log:
    """A log from a ``.csv`` or ``.npz`` file (by its suffix)."""
    p = Path(path)
    suffix = p.suffix.lower()
    if suffix == ".csv":
        return read_csv(p)
    if suffix == ".npz":
        return read_npz(p)
    raise LogError(f"{p}: a log must be a .csv or a stored run .npz (got {suffix or 'no suffix'})")
