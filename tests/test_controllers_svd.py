"""controllers/svd.py: the truncated pseudo-inverse step is scipy's ``pinv`` with the module's
rule σ_min = max(ε_rel σ_max, ε_abs), checked against the SVD sum written out and on both
sides of each threshold."""

from __future__ import annotations

import numpy as np
import pytest

from controllers.svd import SVDTuning, cutoff, pinv_step


def _matrix(sigmas: list[float], n: int, p: int, seed: int = 0) -> tuple[np.ndarray, ...]:
    """A (n × p) matrix with the given singular values, and its U, V."""
    rng = np.random.default_rng(seed)
    U, _ = np.linalg.qr(rng.normal(size=(n, n)))
    V, _ = np.linalg.qr(rng.normal(size=(p, p)))
    k = len(sigmas)
    return U[:, :k] @ np.diag(sigmas) @ V[:, :k].T, U[:, :k], V[:, :k]


def _sum(A: np.ndarray, b: np.ndarray, level: float) -> np.ndarray:
    """The module docstring's definition: Σ over σ_i > σ_min of v_i u_iᵀ b / σ_i."""
    U, s, Vt = np.linalg.svd(A, full_matrices=False)
    keep = s > level
    return Vt[keep].T @ ((U[:, keep].T @ b) / s[keep])


@pytest.mark.parametrize("seed", range(20))
def test_pinv_step_is_the_truncated_svd_sum(seed):
    rng = np.random.default_rng(seed)
    n, p = int(rng.integers(1, 7)), int(rng.integers(1, 41))
    A = rng.normal(size=(n, p)) * 10.0 ** rng.uniform(-3, 3, p)  # columns of mixed units
    b = rng.normal(size=n)
    for threshold, atol in ((1e-3, 0.0), (1e-2, 3.0), (0.0, 1e-6), (0.5, 0.0)):
        level = max(threshold * np.linalg.svd(A, compute_uv=False)[0], atol)
        want = _sum(A, b, level)
        got = pinv_step(A, b, threshold, atol)
        np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-12 * np.abs(want).max(initial=1))


def test_cutoff_is_the_larger_of_the_relative_and_absolute_levels():
    A, _, _ = _matrix([4.0, 1.0], 2, 3)
    assert cutoff(A, 0.1, 0.0) == pytest.approx(0.4, rel=1e-14)  # ε_rel σ_max
    assert cutoff(A, 0.1, 0.3) == pytest.approx(0.4, rel=1e-14)  # the relative one wins
    assert cutoff(A, 0.1, 0.5) == 0.5  # the absolute one wins
    assert cutoff(np.zeros((2, 3)), 0.1, 0.0) == 0.0


@pytest.mark.parametrize(("threshold", "atol", "rule"), [(0.25, 0.0, "rel"), (0.0, 1.0, "abs")])
def test_the_threshold_cuts_on_both_sides(threshold, atol, rule):
    # σ = (4, 1): σ2 sits at ε_rel σ_max = 1 (rel) or at ε_abs = 1 (abs); 1e-6 either side
    A, U, V = _matrix([4.0, 1.0], 2, 3, seed=1)
    b = np.array([0.3, -0.7])
    both = V @ ((U.T @ b) / np.array([4.0, 1.0]))
    first = V[:, 0] * (U[:, 0] @ b) / 4.0
    scale = 1.0 + 1e-6
    if rule == "rel":  # a level just below σ2 keeps it, just above drops it
        below, above = pinv_step(A, b, threshold / scale), pinv_step(A, b, threshold * scale)
    else:
        below, above = pinv_step(A, b, 0.0, atol / scale), pinv_step(A, b, 0.0, atol * scale)
    np.testing.assert_allclose(below, both, rtol=1e-12)
    np.testing.assert_allclose(above, first, rtol=1e-12)


def test_a_zero_singular_value_is_never_inverted():
    A = np.array([[2.0, 0.0, 0.0], [0.0, 0.0, 0.0]])  # σ = (2, 0) exactly
    b = np.array([1.0, 2.0])
    got = pinv_step(A, b, 0.0, 0.0)  # both thresholds 0: the level is 0, σ2 = 0 is not above
    np.testing.assert_array_equal(got, [0.5, 0.0, 0.0])
    np.testing.assert_allclose(got, np.linalg.lstsq(A, b, rcond=None)[0], rtol=1e-14)


def test_everything_truncated_or_empty_is_zero():
    A, _, _ = _matrix([2.0, 1.0], 2, 3)
    b = np.ones(2)
    assert np.array_equal(pinv_step(A, b, 0.0, atol=2.0 * (1 + 1e-9)), np.zeros(3))
    assert np.count_nonzero(pinv_step(A, b, 0.0, atol=2.0 * (1 - 1e-9))) == 3  # σ_max kept
    assert np.array_equal(pinv_step(np.zeros((2, 3)), b, 1e-3), np.zeros(3))
    assert pinv_step(np.zeros((0, 4)), np.zeros(0), 1e-3).shape == (4,)


def test_the_tuning_step_scales_by_gamma():
    A, _, _ = _matrix([3.0, 0.5], 2, 4, seed=3)
    b = np.array([1.0, -1.0])
    tuning = SVDTuning(svd_gamma=7.0, svd_threshold=1e-3, svd_atol=0.0)
    np.testing.assert_allclose(tuning.step(A, b), 7.0 * pinv_step(A, b, 1e-3), rtol=1e-14)
