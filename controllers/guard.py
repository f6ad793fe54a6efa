"""The referee's rules for a law's output, and a controller from outside the package.

:func:`check_output` is the referee's slow path (:class:`bench.sim.law.SampledLaw` calls it
for **every** law, built-in or outside, whenever a sample's output is not already two
float64 arrays of the right shapes): the output must be ``(tau, xdot)`` with ``tau`` of shape
``(n,)`` exactly (``(B, n)`` for a law stacked over B episodes; an ``n - 1`` vector is *not*
broadcast) and ``xdot`` of the state's shape, real numbers (booleans, complex numbers,
strings and objects are refused; integers and lists of numbers are converted to float64,
which changes no number). A violation is a :class:`LawOutputError`, whose message the loop
completes with the sample and its time (:meth:`LawOutputError.at`).

:func:`guarded` builds an outside controller: a failing constructor (or parameter class),
``sys.exit`` in it, or a negative ``n_extra()`` is one line naming it. Its law is wrapped:
an exception of the user's code (``SystemExit`` included) is a :class:`LawOutputError` with
the sample and time, and what it prints (stdout and stderr, constructor and law) goes to
:attr:`Captured.text`, kept in the run's record (:attr:`bench.sim.episode.Episode.law_output`),
never to the CLI's stdout. ``KeyboardInterrupt`` is not caught: from the user's Ctrl-C it
must interrupt, and a law cannot be told apart from the signal that raised it there.

:func:`bench.experiments.episode.run_episode` reports a :class:`LawOutputError` as a
:class:`~benchcore.errors.ControllerError` (one line, exit status 2): it is deliberately not a
project error inside the loop, where a law raising one ends the run as diverged
(``bench/sim/law.py``, ``LAW_FAILURES``), as do numpy's ``LinAlgError`` and
``FloatingPointError``, which pass through. A non-finite output is not refused here: the
loop's exact check (step 7) ends such a run as diverged at that sample, as for a built-in law.
"""

from __future__ import annotations

import contextlib
import io
from collections.abc import Callable
from typing import Any, TypeVar

import numpy as np

from benchcore.errors import AdaptiveBenchError, ControllerError
from controllers.base import Controller
from controllers.external import first_line

T = TypeVar("T")
#: where :meth:`LawOutputError.at` puts the sample and its time in a message
AT = "{at}"
#: what the referee adds to a failed write into an input (they are read-only)
READ_ONLY = ("the law's inputs (q, q̇, q̈, q_d, q̇_d, q̈_d, x) are read-only: copy one "
             "before changing it (e = ref_q - q, or e = ref_q.copy())")


class LawOutputError(Exception):
    """A law returned something the harness cannot use, or the user's law raised.

    The message holds :data:`AT` where the sample and time go (:meth:`at`).
    """

    def at(self, k: int, t: float) -> LawOutputError:
        """This error with the sample ``k`` and the law's time ``t`` [s] filled in."""
        return LawOutputError(str(self).replace(AT, f"at sample {k} (t = {t:g} s)"))


def _real(what: str, v: Any, want: tuple[int, ...], meaning: str, label: str) -> Any:
    try:
        a = np.asarray(v)
    except Exception:  # a ragged list, an object numpy cannot hold
        a = np.asarray(None)
    if a.dtype.kind not in "fiu":
        raise LawOutputError(f"controller {label}: law returned {what} of type {a.dtype} "
                             f"{AT}; expected real numbers")
    if a.shape == () and want == (1,):  # one number for the one axis: unambiguous
        a = a.reshape(1)
    if a.shape != want:
        raise LawOutputError(f"controller {label}: law returned {what} of shape {a.shape} "
                             f"{AT}; expected {want} ({meaning})")
    return a if a.dtype == np.float64 else a.astype(np.float64)


def check_initial_state(x0: Any, p: int, n_extra: int, label: str) -> Any:
    """A law's initial state checked, as a float64 array: :math:`x_c(0)` holds the ``p``
    estimates first, then ``n_extra`` more states (:class:`~controllers.base.Controller`),
    so it has ``p + n_extra`` real numbers (the record reads the estimates from it).

    Raises:
        ControllerError: anything else (one line naming the law).
    """
    want = p + n_extra
    try:
        a = np.asarray(x0)
    except Exception:  # a ragged list, an object numpy cannot hold
        a = np.asarray(None)
    if a.dtype.kind not in "fiu" or a.shape != (want,):
        got = f"shape {a.shape}" if a.dtype.kind in "fiu" else f"type {a.dtype}"
        raise ControllerError(f"controller {label}: initial_state returned {got}; expected "
                              f"({want},) real numbers (the {p} estimates, then n_extra() = "
                              f"{n_extra} more states)")
    return a if a.dtype == np.float64 else a.astype(np.float64)


def check_output(out: Any, n: int, x_shape: tuple[int, ...], label: str) -> tuple[Any, Any]:
    """The output of a law checked and as float64 arrays (the referee's slow path).

    Args:
        out: what the law returned.
        n: inputs per episode.
        x_shape: the state's shape (its leading axes are the episodes of a stacked law).
        label: the law for messages.

    Raises:
        LawOutputError: not ``(tau, xdot)`` of real numbers of shapes ``(..., n)`` and
            ``x_shape`` (the message holds :data:`AT`).
    """
    if not (isinstance(out, tuple | list) and len(out) == 2):
        got = f"{type(out).__name__} of {len(out)}" if isinstance(out, tuple | list) else \
            type(out).__name__
        raise LawOutputError(f"controller {label}: law must return (tau, xdot), got {got} "
                             f"{AT}")
    tau = _real("tau", out[0], (*x_shape[:-1], n), "one input per axis", label)
    xdot = _real("xdot", out[1], x_shape, "the shape of the state x", label)
    return tau, xdot


def constructed(label: str, build: Callable[[], T]) -> T:
    """Run the user's constructor ``build`` (a controller's or its parameter class's): a
    failure is one line naming the controller.

    Raises:
        ControllerError: the constructor failed (one line with its reason).
    """
    try:
        return build()
    except AdaptiveBenchError as exc:
        raise ControllerError(f"controller {label}: {exc}") from None
    except SystemExit as exc:
        raise ControllerError(f"controller {label}: the constructor called "
                              f"sys.exit({exc.code!r})") from None
    except Exception as exc:  # the user's code: any failure is one line
        raise ControllerError(f"controller {label}: the constructor failed: "
                              f"{first_line(exc)}") from None


class Captured:
    """What the user's code printed (stdout and stderr, in order), for the run's record."""

    def __init__(self) -> None:
        self._buf = io.StringIO()

    @contextlib.contextmanager
    def into(self) -> Any:
        """Run the enclosed code with ``sys.stdout`` and ``sys.stderr`` going here."""
        with contextlib.redirect_stdout(self._buf), contextlib.redirect_stderr(self._buf):
            yield

    @property
    def text(self) -> str:
        """Everything printed so far."""
        return self._buf.getvalue()


def guarded(label: str, build: Callable[[], Controller]) -> Controller:
    """Build an outside controller and wrap its law (see the module docstring).

    Args:
        label: the controller for messages (name and reference).
        build: constructs the controller (parameters and instance).

    Raises:
        ControllerError: the constructor failed, or ``n_extra()`` is not an integer >= 0
            (one line with its reason).
    """
    printed = Captured()
    with printed.into():
        ctrl = constructed(label, build)
        extra = constructed(label, ctrl.n_extra)
    if isinstance(extra, bool) or not isinstance(extra, int | np.integer) or extra < 0:
        raise ControllerError(f"controller {label}: n_extra() must be an integer >= 0 "
                              f"(got {extra!r})")
    law = ctrl.law

    def refereed(t: float, q: Any, qd: Any, qdd: Any, ref_q: Any, ref_qd: Any, ref_qdd: Any,
                 x: Any) -> tuple[Any, Any]:
        try:
            with printed.into():
                return law(t, q, qd, qdd, ref_q, ref_qd, ref_qdd, x)  # type: ignore[no-any-return]
        except (AdaptiveBenchError, np.linalg.LinAlgError, FloatingPointError):
            raise  # the loop ends the run as diverged, as for a built-in law
        except SystemExit as exc:
            raise LawOutputError(f"controller {label}: law called sys.exit({exc.code!r}) "
                                 f"{AT}") from None
        except Exception as exc:  # a bug of the user's law: one line, not a traceback
            hint = f"; {READ_ONLY}" if isinstance(exc, ValueError) and \
                "read-only" in str(exc) else ""
            raise LawOutputError(f"controller {label}: law failed {AT}: "
                                 f"{first_line(exc)}{hint}") from None

    ctrl.law = refereed  # type: ignore[method-assign]
    ctrl.label = label  # type: ignore[attr-defined]
    ctrl.printed = printed  # type: ignore[attr-defined]
    return ctrl
