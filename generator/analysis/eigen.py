"""Numeric linearization about the operating point and eigen-analysis.

:func:`linearize` evaluates the exact symbolic linearization of
:mod:`generator.core.linearize` at numbers (A, B and, for Lagrange-rate
models, the second-order form M, C, K, F); :func:`analyse` classifies the
eigenvalues (structural ones, oscillatory modes with frequency and damping
ratio) into a verdict among :data:`VERDICTS`; :func:`charpoly` and
:func:`routh_hurwitz` give the characteristic polynomial and its
Routh-Hurwitz test.
"""
from dataclasses import dataclass, field
import math

import casadi as ca
import numpy as np

from ..core.declarations import finite_number
from ..core.errors import FlexgenError, NonFiniteError, UnknownNameError
from ..core.linearize import (_fun, _varies, check_constraints, check_mass_matrix, check_steady,
                              is_time_varying, operating_point_expr, second_order, tangent_basis)

#: Relative tolerance under which an eigenvalue counts as structural (0 or
#: +-i*rate for a declared kinematic rate) and under which a real part counts
#: as zero: STRUCTURAL_TOL * max(1, spectral radius).
STRUCTURAL_TOL = 1e-7
VERDICTS = ("asymptotically_stable", "marginal", "unstable")

#: An eigenvalue with Im z <= REAL_SPLIT |z| is a real (non-oscillating)
#: one: a k-fold real eigenvalue with a Jordan block is split by round-off
#: into a ring of radius ~ (eps |A|^k)^(1/k) around it (3e-5 for k = 3 and
#: couplings of 10, 1e-3 of an eigenvalue -0.03), e.g. the triple -0.0319 of
#: dual_spin with damper=platform, fuel=rotor, arrays=2 comes out as
#: -0.0319 +- 2e-6 i.  Physically nothing is lost: such a "mode" (damping
#: ratio above 0.99995) decays by exp(-2 pi / REAL_SPLIT) = e^-628 per period.
REAL_SPLIT = 1e-2


def oscillatory(z, tol):
    """Whether eigenvalue ``z`` is the upper member of an oscillating pair:
    Im z above the structural tolerance ``tol`` and above REAL_SPLIT |z|."""
    return z.imag > tol and z.imag > REAL_SPLIT * abs(z)


@dataclass
class Linearization:
    model: str
    states: list
    inputs: list
    params: dict
    t: float
    x0: np.ndarray
    u0: np.ndarray
    A: np.ndarray
    B: np.ndarray
    M: np.ndarray = None
    C: np.ndarray = None
    K: np.ndarray = None
    F: np.ndarray = None
    time_varying: bool = False
    structural_rates: list = field(default_factory=list)
    tangent: np.ndarray = None    # constrained models: orthonormal basis of the constraint tangent space
    nv: int = None                # number of speeds (the last nv states); None: no kinematic test

    @property
    def A_reduced(self):
        """A restricted to the tangent space of the constraints (the physical
        dynamics: the finite eigenvalues of the DAE); A itself otherwise."""
        if self.tangent is None:
            return self.A
        N = self.tangent
        return N.T @ self.A @ N

    @property
    def eigenvalues(self):
        Ar = self.A_reduced
        ev = np.linalg.eigvals(Ar) if Ar.size else np.zeros(0, complex)
        return np.array(sorted(ev, key=lambda z: (round(z.real, 12), round(z.imag, 12))))

    @property
    def kinematic_eigenvalues(self):
        """The eigenvalues of the attitude kinematics (:func:`kinematic_eigenvalues`)."""
        if self.nv is None:
            return np.zeros(0, complex)
        C = np.eye(self.A.shape[0])[self.A.shape[0] - self.nv:]
        if self.tangent is not None:
            C = C @ self.tangent
        return kinematic_eigenvalues(self.A_reduced, C)

    def analysis(self):
        return analyse(self.eigenvalues, self.structural_rates, self.kinematic_eigenvalues)

    def damping_split(self):
        """``(D, G, Ks, Kc)`` of the second-order form, or None."""
        if self.C is None:
            return None
        return (0.5 * (self.C + self.C.T), 0.5 * (self.C - self.C.T),
                0.5 * (self.K + self.K.T), 0.5 * (self.K - self.K.T))

    def to_dict(self):
        """The documented JSON object of ``python -m generator linearize``."""
        def mat(a):
            return None if a is None else [[_num(v) for v in row] for row in np.atleast_2d(a)]
        an = self.analysis()
        d = {
            "model": self.model, "states": self.states, "inputs": self.inputs,
            "params": {k: _num(v) for k, v in self.params.items()},
            "operating_point": {"x": dict(zip(self.states, map(_num, self.x0))),
                                "u": dict(zip(self.inputs, map(_num, self.u0)))},
            "A": mat(self.A), "B": [[_num(v) for v in row] for row in self.B] if self.B.size
            else [[] for _ in self.states],
            "M": mat(self.M), "C": mat(self.C), "K": mat(self.K),
            "F": None if self.F is None else [[_num(v) for v in row] for row in self.F],
            "eigenvalues": [[_num(z.real), _num(z.imag)] for z in self.eigenvalues],
            "time_varying": self.time_varying, "t": self.t,
            "verdict": an["verdict"], "structural": an["structural"], "kinematic": an["kinematic"],
            "modes": an["modes"], "decay_rates": an["decay_rates"], "tolerance": an["tolerance"],
        }
        return d


def _num(v):
    v = float(v) + 0.0   # no -0.0 in the JSON
    return v if math.isfinite(v) else None


def analyse(ev, structural_rates=(), kinematic=()):
    """Classify eigenvalues: structural ones (0, +-i*rate for each declared
    kinematic rate, and the ``kinematic`` eigenvalues of the attitude
    kinematics, :func:`kinematic_eigenvalues`), oscillatory modes (frequency,
    damping ratio) and a verdict among :data:`VERDICTS`."""
    ev = np.asarray(ev, complex)
    structural, kin, tol = structural_mask(ev, structural_rates, kinematic)
    phys = ev[~structural]
    if np.any(phys.real > tol):
        verdict = "unstable"
    elif np.all(phys.real < -tol):
        verdict = "asymptotically_stable"
    else:
        verdict = "marginal"
    modes, decays = [], []
    for z in phys:
        if not oscillatory(z, tol) and z.imag >= -REAL_SPLIT * abs(z) and z.real < -tol:
            decays.append(-z.real)
        if oscillatory(z, tol):
            wn = abs(z)
            modes.append({"frequency_rad_s": wn, "frequency_hz": wn / (2 * math.pi),
                          "damped_rad_s": z.imag, "damping_ratio": -z.real / wn})
    return {"verdict": verdict, "tolerance": tol,
            "structural": [[float(z.real), float(z.imag)] for z in ev[structural]],
            "kinematic": [[float(z.real) + 0.0, float(z.imag) + 0.0] for z in ev[kin]],
            "modes": sorted(modes, key=lambda d: d["frequency_rad_s"]),
            "decay_rates": sorted(float(r) for r in decays)}


def structural_mask(ev, structural_rates=(), kinematic=()):
    """``(structural, kinematic, tol)``: masks of the entries of ``ev`` that
    are structural (0, +-i*rate of a declared rate, or one of the
    ``kinematic`` eigenvalues) and of those matched to ``kinematic``, and the
    tolerance STRUCTURAL_TOL * max(1, spectral radius)."""
    ev = np.asarray(ev, complex)
    scale = max(1.0, float(np.max(np.abs(ev)))) if ev.size else 1.0
    tol = STRUCTURAL_TOL * scale
    structural = np.zeros(ev.size, bool)
    for k, z in enumerate(ev):
        if abs(z) <= tol:
            structural[k] = True
        for r in structural_rates:
            if r != 0 and abs(z.real) <= tol and abs(abs(z.imag) - abs(r)) <= tol:
                structural[k] = True
    kin = _match(ev, kinematic, np.zeros(ev.size, bool), tol)
    return structural | kin, kin, tol


def _match(ev, targets, taken, tol):
    """Mask of the entries of ``ev`` nearest to each of ``targets`` (one each,
    within 100 tol, skipping those already ``taken``)."""
    mask = np.zeros(ev.size, bool)
    for z in np.asarray(targets, complex):
        free = np.flatnonzero(~mask & ~taken)
        if not free.size:
            break
        k = free[np.argmin(np.abs(ev[free] - z))]
        if abs(ev[k] - z) <= 100 * tol:
            mask[k] = True
    return mask


def kinematic_eigenvalues(A, C, rtol=1e-9):
    """Eigenvalues of the attitude kinematics: A restricted to its largest
    invariant subspace on which the speeds ``C x`` vanish (the unobservable
    subspace of (A, C)).  Motions in it change coordinates only, never a
    speed: cyclic coordinates (0), the quaternion's norm direction and the
    +-i*Omega/2 pairs of a quaternion, the +-i*Omega pairs of Euler angles
    referenced to an inertial frame, for any parametrization.  Computed by
    V_0 = ker C, V_k+1 = {x in V_k : A x in V_k} with SVD rank decisions at
    ``rtol * max(1, |A|)``."""
    A = np.asarray(A, float)
    if not A.size:
        return np.zeros(0, complex)
    tol = rtol * max(1.0, float(np.linalg.norm(A, 2)))
    B = _null(np.asarray(C, float), tol)
    while B.shape[1]:
        R = A @ B
        E = R - B @ (B.T @ R)
        N = _null(E, tol)
        if N.shape[1] == B.shape[1]:
            break
        B = B @ N
    if not B.shape[1]:
        return np.zeros(0, complex)
    return np.linalg.eigvals(B.T @ A @ B)


def _null(E, tol):
    """Orthonormal basis (columns) of the numerical null space of ``E``."""
    n = E.shape[1]
    if E.shape[0] == 0:
        return np.eye(n)
    _, sv, vt = np.linalg.svd(E)
    rank = int(np.sum(sv > tol))
    return vt[rank:].T.copy()


def linearize(model, params=None, t=0.0, inputs=None, check=True, eq=None):
    """Linearize ``model`` about its operating point at time ``t``.

    ``params``: name -> value overrides; ``inputs``: overrides of the nominal
    inputs.  Raises :class:`OperatingPointError` if the point is not an
    equilibrium / steady motion (residual reported), and
    :class:`SingularMassMatrixError` if M is singular there.
    """
    t = finite_number(t, "the time t of the linearization")
    eq = eq or model.equations()
    pv = model.resolve_params(params)
    p = np.array([pv[n] for n in model.param_names], float)
    xt, u0s, _ = operating_point_expr(model, eq)
    fop = _fun("op", [eq.t, eq.p], [xt, u0s])
    x0, u0 = (np.array(a, float).ravel() for a in fop(t, p))
    if inputs:
        for k, val in inputs.items():
            if k not in model.input_names:
                raise UnknownNameError("input", k, model.input_names, model.name)
            u0[model.input_names.index(k)] = finite_number(val, f"input {k!r}")
    _finite(model, "operating point", model.state_names, x0)
    _finite(model, "nominal input", model.input_names, u0)
    F = model.functions()
    check_mass_matrix(model, F, t, x0, p)
    xdot = np.array(F["rhs"](t, x0, u0, p)[0], float).ravel()
    if check and model.operating_point is not None and model.operating_point.kind != "nominal":
        check_steady(model, eq, xdot, x0)
        check_constraints(model, eq, t, x0, p)
    _finite(model, "right-hand side at the operating point", [f"d({n})/dt" for n in model.state_names], xdot)
    dfdx, dfdu = F["jac"](t, x0, u0, p)[:2]
    A, B = np.array(dfdx, float), np.array(dfdu, float).reshape(len(x0), -1)
    _finite(model, "state matrix A", [f"column {n}" for n in model.state_names],
            np.max(np.abs(A), axis=0) if A.size else [])
    _finite(model, "input matrix B", model.input_names, np.max(np.abs(B), axis=0) if B.size else [])
    pv = dict(pv, **{s.name: s.value for s in model.structurals})
    lin = Linearization(model.name, model.state_names, model.input_names, pv, float(t), x0, u0, A, B,
                        time_varying=is_time_varying(model, eq) and _varies(model, eq, p),
                        structural_rates=[float(ca.Function("r", [eq.p], [r])(p))
                                          for r in model.structural_rates],
                        nv=eq.v.numel() if model.attitudes else None)
    if model.angle_form and eq.nc == 0 and eq.q.numel() == eq.v.numel():
        lin.M, lin.C, lin.K, lin.F = second_order(eq, t, x0, u0, p, xdot)
    if eq.nc:
        lin.tangent = tangent_basis(eq, t, x0, p)
    return lin


def _finite(model, what, names, values):
    """:class:`NonFiniteError` naming the first non-finite entries of ``values``."""
    bad = [n for n, v in zip(names, values) if not np.isfinite(v)]
    if bad:
        raise NonFiniteError(f"{what} of {model.name} is not finite ({', '.join(bad[:4])}); "
                             "check the parameter values")


def charpoly(A):
    """Characteristic polynomial coefficients (highest power first) by the
    Faddeev-LeVerrier recursion: independent of the eigenvalue solver."""
    A = np.asarray(A, float)
    n = A.shape[0]
    c = [1.0]
    Mk = np.zeros_like(A)
    for k in range(1, n + 1):
        Mk = A @ Mk + c[-1] * np.eye(n)
        c.append(-np.trace(A @ Mk) / k)
    return np.array(c)


def routh_hurwitz(coeffs, rtol=1e-9):
    """Number of roots with positive real part of the polynomial ``coeffs``
    (highest power first), from the sign changes in the first column of the
    Routh array.  Roots at 0 are factored out first; a zero row (roots
    symmetric about the origin, such as +-i*w) is replaced by the derivative
    of its auxiliary polynomial; a zero leading entry by a small epsilon.
    Meant for small systems (n <= ~10): the array is ill-conditioned beyond."""
    c = np.trim_zeros(np.asarray(coeffs, float), "f")
    scale = float(np.max(np.abs(c))) if c.size else 1.0
    while c.size > 1 and abs(c[-1]) <= rtol * scale:
        c = c[:-1]
    n = c.size - 1
    if n <= 0:
        return 0
    width = n // 2 + 1
    eps = rtol * scale
    r0, r1 = np.zeros(width), np.zeros(width)
    r0[:len(c[0::2])] = c[0::2]
    r1[:len(c[1::2])] = c[1::2]
    table = [r0, r1]
    for i in range(2, n + 1):
        prev2, prev = table[-2], table[-1]
        if np.all(np.abs(prev) <= 10 * eps):
            order = n - (i - 2)       # degree of the auxiliary polynomial held in prev2
            prev = np.array([prev2[k] * (order - 2 * k) if order - 2 * k > 0 else 0.0
                             for k in range(width)])
        if abs(prev[0]) <= eps:
            prev = prev.copy()
            prev[0] = eps
        table[-1] = prev
        new = np.zeros(width)
        for k in range(width - 1):
            new[k] = (prev[0] * prev2[k + 1] - prev2[0] * prev[k + 1]) / prev[0]
        table.append(new)
    first = np.array([r[0] for r in table[:n + 1]])
    return int(np.sum(np.sign(first[:-1]) * np.sign(first[1:]) < 0))


def spectral_radius(model, params=None, jac=None):
    """rho(A): the largest eigenvalue magnitude of the full state Jacobian
    at the operating point at t = 0, or 0.0 when the model has no valid
    operating point there (the generated demo then keeps its default step).
    ``jac``: the model's ``jac`` Function when the caller has built it
    already (the code generator's table: the same values)."""
    try:
        eq = model.equations()
        p = np.array(model.param_vector(params), float)
        xt, u0s, _ = operating_point_expr(model, eq)
        x0, u0 = (np.array(a, float).ravel() for a in _fun("op", [eq.t, eq.p], [xt, u0s])(0.0, p))
        jac = model.functions()["jac"] if jac is None else jac
        A = np.array(ca.densify(jac(0.0, x0, u0, p)[0]), float)
        return float(np.max(np.abs(np.linalg.eigvals(A)))) if A.size else 0.0
    except (FlexgenError, ArithmeticError, np.linalg.LinAlgError):   # no valid operating point
        return 0.0
