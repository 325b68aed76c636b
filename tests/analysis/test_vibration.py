"""Free-vibration tools: deterministic Ritz and convergence tables."""
import numpy as np
import scipy.linalg as sl

import functools

import generator
from generator.analysis import vibration
from generator.core.ritz import ritz_deterministic


def test_ritz_deterministic_matches_lapack():
    """mpmath Cholesky + Jacobi eigenvalues equal scipy's eigh (1e-12
    relative) with M-orthonormal modes (1e-13)."""
    rng = np.random.default_rng(5)
    A = rng.normal(size=(7, 7))
    B = rng.normal(size=(7, 7))
    M, K = A @ A.T + 7 * np.eye(7), B @ B.T
    ev, V = ritz_deterministic(M, K)
    assert np.allclose(ev, sl.eigh(K, M, eigvals_only=True), rtol=1e-12, atol=1e-13)
    assert np.allclose(V.T @ M @ V, np.eye(7), atol=1e-13)
    assert np.allclose(K @ V, M @ V @ np.diag(ev), atol=1e-11)


def test_convergence_table_monotone():
    """hybrid_beam frequencies decrease as Ritz functions are added."""
    rows = vibration.convergence_table(functools.partial(generator.load, "hybrid_beam"), "ritz_functions", [6, 8, 12], n_modes=3, modes=3)
    f = np.array([r[1] for r in rows])
    assert np.all(np.diff(f, axis=0) <= 1e-9 * f[1:])
    text = vibration.format_table(rows, "ritz_functions")
    assert text.splitlines()[0].startswith("| ritz_functions | mode 1")


def test_a_split_repeated_real_eigenvalue_is_no_mode():
    """A triple real eigenvalue -s with a Jordan block comes out of LAPACK as
    a ring of radius ~ (eps |A|)^(1/3) around -s: with |A| ~ 10 its members
    have Im ~ 1e-5, far above the structural tolerance 1e-7 |A|.  It is a
    decay (eigen.REAL_SPLIT: Im <= 1e-2 |z|), listed in decay_rates, not a
    vibration mode; an oscillating pair -s +- 0.05 s i (damping ratio
    0.9988) stays a mode."""
    from generator.analysis import eigen
    s = 0.0319
    J = np.array([[-s, 10.0, 0.0], [0.0, -s, 10.0], [0.0, 0.0, -s]])
    rng = np.random.default_rng(1)
    Q, _ = np.linalg.qr(rng.standard_normal((3, 3)))
    ev = np.linalg.eigvals(Q @ J @ Q.T)
    assert np.max(np.abs(ev.imag)) > 1e-7 * max(1.0, np.max(np.abs(ev)))   # split by round-off
    an = eigen.analyse(ev)
    assert an["modes"] == []
    assert len(an["decay_rates"]) == 3 and np.allclose(an["decay_rates"], s, rtol=1e-2)
    pair = np.array([-s + 0.05 * s * 1j, -s - 0.05 * s * 1j])
    an = eigen.analyse(pair)
    assert len(an["modes"]) == 1 and an["decay_rates"] == []
    assert abs(an["modes"][0]["damping_ratio"] - 1 / np.sqrt(1 + 0.0025)) < 1e-12


def test_dual_spin_with_damper_and_fuel_has_no_spurious_slow_mode():
    """dual_spin (damper=platform, fuel=rotor, arrays=2) has a triple real
    eigenvalue near -0.0319 1/s that round-off splits by 2e-6 i: before
    eigen.REAL_SPLIT it was listed as a 0.0319 rad/s "mode" of damping ratio
    1.0000 and set the report's response to 1,183 s.  Now the slowest mode
    is the 1.847 rad/s pair and the decay is in decay_rates."""
    import generator
    from generator.app.report import response_length
    m = generator.load("dual_spin", damper="platform", fuel="rotor", arrays=2)
    an = m.linearize().analysis()
    wn = [md["frequency_rad_s"] for md in an["modes"]]
    assert min(wn) > 1.8
    slow = [r for r in an["decay_rates"] if abs(r - 0.0319) < 1e-3]
    assert len(slow) == 3
    assert abs(response_length(an) - 3 / min(an["decay_rates"])) < 1e-9
