"""bench.sim.divergence.first_bad: the first diverged sample of a block, and its reason."""

from __future__ import annotations

import numpy as np

from bench.sim.divergence import first_bad


def _block(n_x: int, k: int = 8) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    X = np.zeros((k + 1, n_x))
    TAU = np.ones((k, 2))
    Q = np.zeros((k, 2))
    R = np.full((k, 2), 0.1)
    return X, TAU, Q, R


def test_a_clean_block_has_no_hit_with_or_without_a_law_state() -> None:
    for n_x in (0, 3):  # a law without a state records X with zero columns
        X, TAU, Q, R = _block(n_x)
        assert first_bad(X, TAU, Q, R, 0, 8, 1.0) is None


def test_a_stateless_law_input_beyond_1e100_is_found_at_its_sample() -> None:
    X, TAU, Q, R = _block(0)
    TAU[3] = 1e300
    assert first_bad(X, TAU, Q, R, 0, 8, 1.0) == (3, "state, estimate or input beyond 1e100")
    TAU[2, 1] = np.nan
    assert first_bad(X, TAU, Q, R, 0, 8, 1.0) == (2, "non-finite state, estimate or input")


def test_the_tracking_error_bound_and_an_empty_block() -> None:
    X, TAU, Q, R = _block(2)
    R[5, 0] = 2.0
    assert first_bad(X, TAU, Q, R, 0, 8, 1.0) == (5, "tracking error beyond 1 (controller units)")
    assert first_bad(X, TAU, Q[:0], R, 4, 4, 1.0) is None
