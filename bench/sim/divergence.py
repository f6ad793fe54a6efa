"""How a run ends early: non-finite or huge values, an error beyond its bound, a MuJoCo
warning or error, or records that would not fit in memory.

Every MuJoCo warning (an unstable state it reset, a bad input it zeroed, a full contact or
constraint buffer) is taken as a divergence of the run at the sample whose physics step raised
it; its kind and MuJoCo's own text are the reason. So is a MuJoCo *error* during a step
(``mujoco.FatalError``: its stack overflowed, ``mj_stackAlloc``, when contacts appear that
the ``<size memory>`` of the file cannot hold): the episode whose call raised it ends there
(:func:`engine_error`), the others of a batch go on. The checks of the records are exact: they
find the first diverged sample, whatever the block of samples checked at once.
"""

from __future__ import annotations

import os
import threading
from collections.abc import Iterator
from contextlib import contextmanager

import mujoco
import numpy as np

from bench.errors import ConfigError
from controllers.base import Array

_HUGE = 1e100
#: samples between two vectorised divergence checks of the records (a check is exact: it
#: finds the first diverged sample of the block, so the block size changes no result)
CHECK_EVERY = 64
_WARNINGS = tuple(w for w in dir(mujoco.mjtWarning) if w.startswith("mjWARN_"))
#: a run may hold at most this share of the machine's memory in its records
_MEMORY_SHARE = 0.5


def first_bad(
    X: Array, TAU: Array, Qb: Array, Rq: Array, k0: int, k1: int, bound: float
) -> tuple[int, str] | None:
    r"""First sample k in [k0, k1) whose step diverged, with the reason, or None.

    Sample k diverged when the controller state after its update :math:`x_{k+1}` or its input
    :math:`\tau_k` is non-finite or beyond 1e100, or when the tracking error
    :math:`\max_i |q_{d,i}(t_k) - q_i(t_k)|` exceeds ``bound`` (the order of the reasons).
    ``Qb`` holds the positions :math:`q` of the samples ``k0 .. k1-1``.
    """
    if k1 <= k0:
        return None
    err = np.abs(Rq[k0:k1] - Qb)
    # fast path, the common case: every entry so small that no row sum can reach 1e100, and
    # every error within the bound (NaN fails every comparison, so it takes the exact path)
    lim = _HUGE / (X.shape[1] + TAU.shape[1])
    # initial=0: a law without a state has X of zero columns (the maximum of |·| is >= 0)
    if np.abs(X[k0 + 1 : k1 + 1]).max(initial=0.0) < lim and \
            np.abs(TAU[k0:k1]).max(initial=0.0) < lim and err.max() <= bound:
        return None
    mag = np.abs(X[k0 + 1 : k1 + 1]).sum(axis=1) + np.abs(TAU[k0:k1]).sum(axis=1)
    bad_val = ~(mag < _HUGE)  # NaN compares False
    bad_err = err.max(axis=1) > bound
    bad = bad_val | bad_err
    if not bad.any():
        return None
    j = int(np.argmax(bad))
    if bad_val[j]:
        finite = np.isfinite(X[k0 + j + 1]).all() and np.isfinite(TAU[k0 + j]).all()
        reason = "state, estimate or input beyond 1e100" if finite else \
            "non-finite state, estimate or input"
    else:
        reason = f"tracking error beyond {bound:g} (controller units)"
    return k0 + j, reason


#: the start of an engine error's message among an episode's MuJoCo messages
ENGINE_ERROR = "MuJoCo error: "


def engine_error(exc: BaseException) -> str:
    """One line for a MuJoCo error raised by a physics call (its message, lines joined)."""
    lines = [ln.strip() for ln in str(exc).splitlines() if ln.strip()]
    return ENGINE_ERROR + ("; ".join(lines) or type(exc).__name__)


def warning_reason(d: mujoco.MjData, messages: list[str]) -> str:
    """The divergence reason for MuJoCo's messages: an engine error's text (the episode ended
    at it), else the warnings' kinds and MuJoCo's own text."""
    for m in messages:
        if m.startswith(ENGINE_ERROR):
            return m
    kinds = [w for w in _WARNINGS if d.warning[getattr(mujoco.mjtWarning, w)].number > 0]
    text = "; ".join(m.strip() for m in dict.fromkeys(messages)) or "(no message)"
    return f"MuJoCo warning {', '.join(kinds) or 'unknown'}: {text}"


class WarningTrap:
    """Collects MuJoCo's warnings during an episode instead of printing them.

    MuJoCo reports an unstable simulation (bad qpos/qvel/qacc/ctrl: it then resets the state
    or zeroes the input) and full contact/constraint buffers through a process-wide warning
    hook; by default it prints to stderr and appends to ``MUJOCO_LOG.TXT``. While the trap
    is active the messages go to :attr:`messages` and the run ends as diverged at the sample
    whose physics step raised the first one.

    The hook is one for the process, the traps are per thread: while any trap is active the
    hook is :func:`_route`, which gives a message to the innermost trap of the thread that
    raised it, so that episodes on several threads (``--scheduler threads``) each get their
    own. A message from a thread without a trap (a worker of a ``mujoco.batch.Batch`` on 2
    threads) goes to the batches stepping at that moment (:func:`batch_stepping`): they use
    a message only as a hint and ask each episode's warning counters which one raised it
    (:mod:`bench.sim.pooled`). The hook of before is given back when the last trap ends.
    """

    def __enter__(self) -> list[str]:
        self.messages: list[str] = []
        with _LOCK:
            if not _ACTIVE:
                _HOOK[0] = mujoco.get_mju_user_warning()
                mujoco.set_mju_user_warning(_route)
            _ACTIVE.append(self.messages)
        _stack().append(self.messages)
        return self.messages

    def __exit__(self, *exc: object) -> None:
        _drop(_stack(), self.messages)
        with _LOCK:
            _drop(_ACTIVE, self.messages)
            if not _ACTIVE:
                mujoco.set_mju_user_warning(_HOOK[0])
                _HOOK[0] = None


_LOCK = threading.Lock()
#: the messages of every active trap (every thread's), and of the batches in a step
_ACTIVE: list[list[str]] = []
_STEPPING: list[list[str]] = []
#: the hook before the first active trap
_HOOK: list[object] = [None]
_LOCAL = threading.local()


def _stack() -> list[list[str]]:
    """This thread's active traps, innermost last."""
    st = getattr(_LOCAL, "stack", None)
    if st is None:
        st = _LOCAL.stack = []
    return st  # type: ignore[no-any-return]


def _drop(lists: list[list[str]], one: list[str]) -> None:
    """Remove ``one`` itself from ``lists`` (not an equal list: two empty ones are equal)."""
    del lists[next(i for i, x in enumerate(lists) if x is one)]


def _route(text: str) -> None:
    """The hook while a trap is active (:class:`WarningTrap`)."""
    own = getattr(_LOCAL, "stack", None)
    if own:
        own[-1].append(text)
        return
    with _LOCK:
        targets = list(_STEPPING) or list(_ACTIVE)
    for t in targets:
        t.append(text)


@contextmanager
def batch_stepping(messages: list[str]) -> Iterator[None]:
    """While a ``mujoco.batch.Batch`` steps on worker threads: their messages go to
    ``messages`` (the batch's trap; :class:`WarningTrap`)."""
    with _LOCK:
        _STEPPING.append(messages)
    try:
        yield
    finally:
        with _LOCK:
            _drop(_STEPPING, messages)


def memory_budget() -> tuple[float, int]:
    """The bytes a run (or a study) may hold: a share of this machine's physical memory, and
    that memory (16 GiB when it cannot be read)."""
    try:
        total = os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    except (ValueError, OSError, AttributeError):
        total = 16 * 2**30
    return _MEMORY_SHARE * total, total


def check_memory(n_samples: int, per_sample: int) -> None:
    """Refuse an episode whose records would not fit in memory (before allocating them)."""
    need = n_samples * per_sample
    budget, total = memory_budget()
    if need > budget:
        raise ConfigError(
            f"the episode would record {n_samples:,} control samples, about "
            f"{need / 2**30:.1f} GiB, more than {_MEMORY_SHARE:.0%} of this machine's "
            f"{total / 2**30:.1f} GiB: shorten duration or lengthen control_period")
