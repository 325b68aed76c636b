"""Euler-Bernoulli beam attached to a body, as an assumed-mode continuum.

Geometry (all vectors in the parent body's axes): the beam is clamped at
``root``; its own axes are the columns of ``axes = [a1 a2 a3]`` (a1 along the
beam, a2 and a3 the two bending directions).  A material point at
``xi = L x`` (x in [0, 1]) sits at

    p(x) = root + (L x - fs(x)) a1 + v(x) a2 + w(x) a3,
    v = sum_i phi_i(x) P_i,  w = sum_i phi_i(x) Q_i,
    fs(x) = 1/2 int_0^xi (v_xi^2 + w_xi^2) dxi   (second-order foreshortening)

(the coordinates P_i are named ``<beam>_y<i>`` and Q_i ``<beam>_z<i>``, never
``_v``/``_w``, so that no bending coordinate reads as a body rate ``<part>_w1..w3``)

and moves with inertial velocity ``V = w_B x p + p_dot (+ v_origin)``.  The
kinetic energy ``T = 1/2 int rhoA |V|^2 dxi`` and the strain energy
``U = 1/2 int (EI_v v_xixi^2 + EI_w w_xixi^2) dxi`` are formed by
:mod:`generator.core.continuum` from these fields: nothing modal is written by
hand.  T is kept exactly to second order in the deformation (the rigid
motion is exact); the centrifugal (geometric) stiffening comes out of the
``w x p`` terms multiplying the foreshortening, as in Kane, Ryan & Banerjee
(1987) and Seltzer 1973 sec. 2.3.  ``stiffening=False`` drops fs: the classic
linear modal model whose chordwise frequency softens as w0^2 - Omega^2.

Options: torsion (``torsion_modes`` with GJ and rho*J), section rotary
inertia (Rayleigh beam, section rotation to first order), a tip mass with a
tip inertia (exact rotation by the tip slopes), modal damping of the
fixed-base modes (``zeta``) or Rayleigh damping (``alpha_m``, ``beta_k``).
``modes=0`` is a rigid, inextensible rod (no bending coordinates).

Deployment (Modi et al. 1983 sec. 4.2, docs/deploy.md): ``L`` may be
an expression of the independent variable, L(t), with deployment rate
L_dot = dL/dt (``Deployment.rate``).  The shapes are scaled to the instantaneous length,
psi(x) with x = xi/L(t), every deployed particle moves out at xi_dot = L_dot,
so the material rate of the deflection is

    Dv/Dt = sum_i P_dot_i psi_i(x) + P_i psi_i'(x) (L_dot/L) (1 - x)

(slots ``("poly", (1, -1), F, 1, i)``), the axial velocity is L_dot a1 and
the foreshortening rate picks up the same convective terms.  Stowed
material pays out from the root: ``stowed_mass`` (e.g. rhoA (L_total - L(t)))
is a point mass at the root, so positions stay continuous when a particle
leaves the stowed part and the mass-weighted particle velocity is the rate
of the first moment (no flux term; docs/deploy.md, "Mass flux at the
root").  The modal stiffness grows like L^-3 (frequencies like L^-2) as
L -> 0: integrate deploying models with BDF (``Model.stiff``).

Every beam also records its mass elements (:mod:`generator.components.deploy`) in
``Beam.elements`` for the system centre of mass, inertia, gravity
gradient and angular momentum; recording them adds nothing to the model.
"""
from dataclasses import dataclass, field
import functools
import math

import casadi as ca
import numpy as np
import sympy as sp

from ..core import kinematics, shapes
from ..core.continuum import Domain, truncate
from . import shared
from .deploy import Assembly, Continuum, Deployment, Rigid
from ..core.errors import DomainError, ModelDefinitionError


@functools.lru_cache(maxsize=None)
def family(kind, n):
    """The assumed-mode family ``kind`` with ``n`` members (cached singletons so
    that Gram integrals are computed once per family)."""
    if n < 1:
        raise DomainError(f"a beam needs at least 1 mode per direction, got {n}")
    if kind == "clamped_free":
        return shapes.ClampedFree(n)
    if kind == "polynomial":
        return shapes.OrthoPolynomials(n, root_order=2)
    if kind == "torsion":
        x = sp.Symbol("x")
        return shapes.SympyFamily([sp.sqrt(2) * sp.sin((2 * k - 1) * sp.pi * x / 2) for k in range(1, n + 1)],
                                  x, name="clamped-free shaft", rate=(2 * n - 1) * math.pi / 2)
    raise DomainError(f"unknown beam shape family {kind!r}: use clamped_free or polynomial")


@dataclass(frozen=True)
class Section:
    """Cross-section properties of a beam, per unit length (numbers or
    parameter symbols): mass ``rhoA``, bending stiffnesses ``EI_v`` (toward
    a2) and ``EI_w`` (toward a3); for torsion ``GJ`` and the polar mass
    moment ``rhoJ``; ``rotary_inertia`` (rho I of the section, Rayleigh
    beam).  Profiles (``rhoA_profile``, ``EI_profile``: shapes.Weight specs
    on [0, 1]) multiply the scale values ``rhoA`` and ``EI_v``/``EI_w``."""
    rhoA: object
    EI_v: object
    EI_w: object
    GJ: object = None
    rhoJ: object = None
    rotary_inertia: object = None
    rhoA_profile: object = None
    EI_profile: object = None


@dataclass(frozen=True)
class Damping:
    """Structural damping of a beam: modal damping ratio ``zeta`` of the
    fixed-base modes (uniform clamped-free beams), or Rayleigh damping
    C = alpha_m M + beta_k K (either or both)."""
    zeta: object = None
    alpha_m: object = None
    beta_k: object = None


@dataclass(frozen=True)
class TipBody:
    """A rigid body at the beam tip: point ``mass`` and principal
    ``inertia`` (J1, J2, J3) in beam axes, rotated exactly by the tip slopes."""
    mass: object = None
    inertia: object = None


@dataclass
class Beam:
    """What :func:`add_beam` registered: the bending coordinates ``P``
    (toward a2) and ``Q`` (toward a3) with their speeds, torsion ``A``, the
    shape family, placement (``axes`` = C_BA, ``root``), the energies it
    added, its mass elements, whether it deploys and its deployment rate."""
    name: str
    L: object
    P: ca.SX
    Q: ca.SX
    Pd: ca.SX
    Qd: ca.SX
    fam: object
    axes: object          # C_BA: a DM, or an SX for per-instance axes (kinematics.axes_matrix)
    root: ca.SX
    A: ca.SX = None           # torsion coordinates
    T: ca.SX = 0
    U: ca.SX = 0
    tip_position: ca.SX = None
    elements: list = field(default_factory=list)   # mass elements (generator.components.deploy)
    deploying: bool = False
    L_dot: object = None      # deployment rate dL/dt of a deploying beam

    @property
    def coords(self):
        return ca.vertcat(self.P, self.Q, self.A if self.A is not None else ca.SX(0, 1))


def add_beam(m, frame, name, *, L, section, root=(0, 0, 0), axes=None, modes=2,
             shape="clamped_free", stiffening=True, torsion_modes=0, damping=None, tip=None,
             deployment=None, gravity=None, mass_centre=None, outputs=True):
    """Add an Euler-Bernoulli beam ``name`` to model ``m``, clamped on the
    body whose motion is ``frame`` (a :class:`~generator.core.kinematics.Frame`).
    Adds its coordinates ``<name>_y1..yn`` (bending toward a2),
    ``<name>_z1..zn`` (toward a3) and ``<name>_t1..`` (torsion), its
    energies, dissipation and tip outputs ``<name>_tip_y``, ``<name>_tip_z``
    (no name matches the body-rate pattern ``<part>_w1..w3``).  ``section``: a
    :class:`Section`; ``damping``: a :class:`Damping`; ``tip``: a
    :class:`TipBody`; ``deployment``: a
    :class:`~generator.components.deploy.Deployment`; ``gravity``: a
    :class:`~generator.components.orbit.GravityGradient`, the beam's own
    gravity-gradient potential; ``mass_centre``: a
    :class:`~generator.components.deploy.MassCentreShift`, the beam's terms
    and shares of the shifting mass centre (Modi et al. 1983 eq. (5)).
    Returns the :class:`Beam`.

    Deploying beam (module docstring): ``L`` an expression of ``m.t`` and
    ``deployment.rate`` its rate dL/dt (differentiated from ``L`` when
    omitted and the independent variable is time; ``rate=0`` with a varying
    L drops the deployment-rate terms); ``deployment.stowed_mass``: mass of
    the undeployed part, a point mass at the root."""
    since = len(m.lagrange_coordinates)
    sec, dmp = section, damping or Damping()
    tip, dep = tip or TipBody(), deployment or Deployment()
    if not isinstance(modes, int) or isinstance(modes, bool) or modes < 0:
        raise DomainError(f"beam {name!r}: modes must be an integer >= 0 (0: rigid rod), got {modes!r}")
    L_dot = dep.rate
    deploying = L_dot is not None or ca.depends_on(ca.SX(L), m.t)
    if deploying:
        L_dot = _deployment_rate(m, name, L, L_dot)
        for opt, val in (("tip=TipBody(inertia=...)", tip.inertia), ("section.rotary_inertia", sec.rotary_inertia),
                         ("torsion_modes", torsion_modes or None)):
            if val is not None:
                raise ModelDefinitionError(
                    f"beam {name!r}: option {opt} is not available for a deploying beam "
                    "(its convective slope rates are not modelled)")
    fam = family(shape, modes) if modes else None
    axes = kinematics.axes_matrix(axes)
    root = ca.vertcat(*root) if isinstance(root, (list, tuple)) else root
    beam = Beam(name, L, *_bending_coordinates(m, name, modes), fam, axes, root)
    small = [beam.P, beam.Q, beam.Pd, beam.Qd]
    T, U, wA, vO, rA, p1, pd1, elements = _material(m, frame, beam, sec, stiffening, small,
                                                    L_dot if deploying else None)
    twist = None
    if torsion_modes:
        Tt, Ut, twist = _torsion(m, beam, sec, torsion_modes, wA, small)
        T, U = T + Tt, U + Ut
    if sec.rotary_inertia is not None:
        T = T + _rotary_inertia(beam, sec, wA)
    beam.tip_position = _place(frame, ca.mtimes(axes, rA + p1))
    T = T + _point_masses(name, tip, dep, beam, wA, vO, rA, p1, pd1, small, elements)
    beam.elements, beam.deploying, beam.L_dot = elements, deploying, L_dot
    if tip.inertia is not None:
        T = T + _tip_inertia(beam, tip, wA, twist, small)
    R = _damping(name, beam, sec, dmp)
    if gravity is not None:
        U = U + gravity.potential(Assembly(elements).second_moment())
    T, U, shares = shared.mass_centre_terms(name, frame, mass_centre, elements, T, U)
    eta, eta_dot = shared.own_coordinates(m, since)
    fixed = dict(modes=modes, shape=shape, stiffening=stiffening, torsion_modes=torsion_modes, outputs=False)
    local = shared.local_builder(m, frame, add_beam, dict(L=L, section=section, root=root, damping=damping, tip=tip,
                                                          deployment=_rated(deploying, L_dot, dep), gravity=gravity,
                                                          mass_centre=mass_centre),
                                 fixed, axes=axes)
    m.add_instance(name, T, U, R, eta=eta, eta_dot=eta_dot, frame_w=frame.w, local=local, **shares)
    beam.T, beam.U = T, U
    if outputs and modes:
        _tip_outputs(m, beam)
    m.part(name, "Euler-Bernoulli beam", f"{modes} {shape} modes per direction"
           + (", foreshortening" if stiffening else ", linear (no stiffening)")
           + (", deploying L(t)" if deploying else ""))
    return beam


def _rated(deploying, rate, dep):
    """The deployment of the local build with its rate filled in (the
    scratch model's length is a symbol: its rate cannot be differentiated)."""
    return Deployment(rate, dep.stowed_mass) if deploying else None


def _place(frame, r):
    """A position in the parent's axes from the parent's origin, made relative
    to the system's reference point when the frame's origin is elsewhere."""
    return r if frame.r is None else frame.r + r


def _bending_coordinates(m, name, modes):
    """``(P, Q, P_dot, Q_dot)``: the bending coordinates toward a2 and a3."""
    if not modes:
        return (ca.SX(0, 1),) * 4
    P, Pd = zip(*[m.coordinate(name, f"y{i + 1}", "m", f"{name} bending toward a2, mode {i + 1}")
                  for i in range(modes)])
    Q, Qd = zip(*[m.coordinate(name, f"z{i + 1}", "m", f"{name} bending toward a3, mode {i + 1}")
                  for i in range(modes)])
    P, Pd, Q, Qd = (ca.vertcat(*a) for a in (P, Pd, Q, Qd))
    return P, Q, Pd, Qd


def _material(m, frame, beam, sec, stiffening, small, L_dot):
    """Kinetic energy of the beam material (exact to second order in the
    deformation) and the bending strain energy, with the quantities the tip
    terms reuse: ``(T, U, w_A, v_O, r_A, p(1), p_dot(1), elements)``."""
    modes, fam, L = beam.P.numel(), beam.fam, beam.L
    dom = Domain(f"{beam.name}_rhoA", [sec.rhoA_profile])
    p, pdot = _fields(dom, beam, stiffening and modes > 0, L_dot)
    C_BA = beam.axes
    wA = ca.mtimes(C_BA.T, frame.w)
    vO = ca.DM.zeros(3) if frame.v is None else ca.mtimes(C_BA.T, frame.v)
    rA = ca.mtimes(C_BA.T, beam.root)
    V = ca.cross(wA, rA + p) + pdot + vO
    T = sec.rhoA * L * dom.integrate(truncate(0.5 * ca.dot(V, V), ca.vertcat(*small), 2, dom.field_symbols))
    elements = [Continuum(f"{beam.name} material", dom, sec.rhoA * L, _place(frame, ca.mtimes(C_BA, rA + p)),
                          ca.mtimes(C_BA, V), ca.vertcat(*small))]
    ek = Domain(f"{beam.name}_EI", [sec.EI_profile])
    kv = sum(ek.slot(("fam", fam, 2, i)) * beam.P[i] for i in range(modes))
    kw = sum(ek.slot(("fam", fam, 2, i)) * beam.Q[i] for i in range(modes))
    U = ek.integrate(0.5 * (sec.EI_v * kv ** 2 + sec.EI_w * kw ** 2)) / L ** 3
    return T, U, wA, vO, rA, dom.evaluate(p, (1.0,)), dom.evaluate(pdot, (1.0,)), elements


def _torsion(m, beam, sec, n, wA, small):
    """Torsion of the shaft (clamped-free sine modes): ``(T, U, twist(x))``."""
    name, L = beam.name, beam.L
    if sec.GJ is None or sec.rhoJ is None:
        raise ModelDefinitionError(f"beam {name!r}: torsion needs GJ and rhoJ")
    tf = family("torsion", n)
    Aq, Ad = zip(*[m.coordinate(name, f"t{i + 1}", "rad", f"{name} torsion, mode {i + 1}")
                   for i in range(n)])
    Aq, Ad = ca.vertcat(*Aq), ca.vertcat(*Ad)
    beam.A = Aq
    small += [Aq, Ad]
    dt = Domain(f"{name}_rhoJ", [sec.rhoA_profile])
    rate = wA[0] + sum(dt.slot(("fam", tf, 0, i)) * Ad[i] for i in range(n))
    T = sec.rhoJ * L * dt.integrate(0.5 * rate ** 2)
    dg = Domain(f"{name}_GJ", [sec.EI_profile])
    tw = sum(dg.slot(("fam", tf, 1, i)) * Aq[i] for i in range(n))
    U = sec.GJ * dg.integrate(0.5 * tw ** 2) / L

    def twist(x):
        return sum(float(tf.values(np.array([x]), 0)[i, 0]) * Aq[i] for i in range(n))
    return T, U, twist


def _rotary_inertia(beam, sec, wA):
    """Section rotary inertia (Rayleigh beam, section rotation to first order)."""
    modes, fam, L = beam.P.numel(), beam.fam, beam.L
    rI = Domain(f"{beam.name}_rhoI", [sec.rhoA_profile])
    vs = sum(rI.slot(("fam", fam, 1, i)) * beam.Pd[i] for i in range(modes)) / L
    ws = sum(rI.slot(("fam", fam, 1, i)) * beam.Qd[i] for i in range(modes)) / L
    return sec.rotary_inertia * L * rI.integrate(0.5 * ((wA[1] - ws) ** 2 + (wA[2] + vs) ** 2))


def _point_masses(name, tip, dep, beam, wA, vO, rA, p1, pd1, small, elements):
    """Kinetic energy of the tip mass and of the stowed (undeployed) part, a
    point mass at the root paying out material (module docstring); both are
    recorded as mass elements."""
    T = 0
    C_BA = beam.axes
    if tip.mass is not None:
        Vt = ca.cross(wA, rA + p1) + pd1 + vO
        T = T + truncate(0.5 * tip.mass * ca.dot(Vt, Vt), ca.vertcat(*small))
        elements.append(Rigid(f"{name} tip mass", tip.mass, beam.tip_position, ca.mtimes(C_BA, Vt),
                              small=ca.vertcat(*small)))
    if dep.stowed_mass is not None:
        Vs = ca.cross(wA, rA) + vO
        T = T + 0.5 * dep.stowed_mass * ca.dot(Vs, Vs)
        elements.append(Rigid(f"{name} stowed part", dep.stowed_mass, beam.root, ca.mtimes(C_BA, Vs)))
    return T


def _tip_inertia(beam, tip, wA, twist, small):
    """Rotational energy of the tip body, rotated exactly by the tip slopes
    and twist (1-2-3 sequence)."""
    slope = _tip_slopes(beam.fam, beam.P, beam.Q, beam.L, beam.P.numel())
    th = ca.vertcat(twist(1.0) if twist else 0, -slope[1], slope[0])
    thd = _rate(th, small)
    _, wt = kinematics.rotating_frame_attitude("123", th, thd, wA)
    J = ca.diag(ca.vertcat(*tip.inertia))
    return truncate(0.5 * ca.dot(wt, ca.mtimes(J, wt)), ca.vertcat(*small))


def _damping(name, beam, sec, dmp):
    """Rayleigh function of the modal (``zeta``) or Rayleigh (``alpha_m``,
    ``beta_k``) damping; 0 when undamped."""
    fam, modes, L, Pd, Qd = beam.fam, beam.P.numel(), beam.L, beam.Pd, beam.Qd
    R = 0
    if dmp.zeta is not None:
        if sec.rhoA_profile is not None or sec.EI_profile is not None:
            raise ModelDefinitionError(f"beam {name!r}: modal damping needs a uniform beam")
        R = R + _modal_damping(fam, modes, dmp.zeta, sec.rhoA, sec.EI_v, L, Pd) + \
            _modal_damping(fam, modes, dmp.zeta, sec.rhoA, sec.EI_w, L, Qd)
    if dmp.alpha_m is not None or dmp.beta_k is not None:
        Gm = shapes.gram(fam)
        Gk = shapes.gram(fam, fam, 2, 2)
        for qd, EI in ((Pd, sec.EI_v), (Qd, sec.EI_w)):
            C = (0 if dmp.alpha_m is None else dmp.alpha_m) * sec.rhoA * L * ca.DM(Gm) \
                + (0 if dmp.beta_k is None else dmp.beta_k) * EI / L ** 3 * ca.DM(Gk)   # SX: no truth value
            R = R + 0.5 * ca.dot(qd, ca.mtimes(C, qd))
    return R


def _tip_outputs(m, beam):
    """The tip deflections toward a2 and a3 as outputs."""
    name, fam, modes, P, Q = beam.name, beam.fam, beam.P.numel(), beam.P, beam.Q
    tip = [float(v) for v in fam.values(np.array([1.0]), 0)[:, 0]]
    m.add_output(f"{name}_tip_y", sum(tip[i] * P[i] for i in range(modes)), "m",
                 f"{name} tip deflection toward a2")
    m.add_output(f"{name}_tip_z", sum(tip[i] * Q[i] for i in range(modes)), "m",
                 f"{name} tip deflection toward a3")


def _deployment_rate(m, name, L, L_dot):
    """dL/dt of a deploying appendage: ``L_dot`` as given, else dL/dt by
    differentiating ``L`` (only when the independent variable is time)."""
    if L_dot is not None:
        return ca.SX(L_dot)
    if m.independent != "t":
        raise ModelDefinitionError(
            f"appendage {name!r}: give L_dot (dL/dt) explicitly when the independent variable "
            f"of model {m.name} is {m.independent!r}")
    return ca.jacobian(ca.SX(L), m.t)


def _rate(expr, small):
    """Time derivative of an expression of coordinates (P, Q, [A]) given the
    list [P, Q, Pd, Qd, (A, Ad)]."""
    qs = [small[0], small[1]] + ([small[4]] if len(small) > 4 else [])
    vs = [small[2], small[3]] + ([small[5]] if len(small) > 4 else [])
    return ca.jtimes(expr, ca.vertcat(*qs), ca.vertcat(*vs))


def _fields(dom, beam, stiffening, L_dot=None):
    """Position p(x) and relative velocity p_dot(x) in beam axes, in slots.
    With ``L_dot`` (deploying beam) p_dot is the material rate: axial
    velocity L_dot, convective terms P psi'(x) (L_dot/L)(1 - x) (Modi et al.
    sec. 4.2) and the material rate of the foreshortening."""
    fam, P, Q, Pd, Qd, L = beam.fam, beam.P, beam.Q, beam.Pd, beam.Qd, beam.L
    n = P.numel()
    e1, e2, e3 = (ca.DM([1, 0, 0]), ca.DM([0, 1, 0]), ca.DM([0, 0, 1]))
    sx = dom.slot(("mono", 1))
    p = L * sx * e1
    pdot = ca.DM.zeros(3) if L_dot is None else L_dot * e1
    for i in range(n):
        s = dom.slot(("fam", fam, 0, i))
        p = p + s * (P[i] * e2 + Q[i] * e3)
        pdot = pdot + s * (Pd[i] * e2 + Qd[i] * e3)
        if L_dot is not None:
            c = dom.slot(("poly", (1, -1), fam, 1, i))       # (1 - x) psi_i'(x)
            pdot = pdot + c * (L_dot / L) * (P[i] * e2 + Q[i] * e3)
    if stiffening:
        Z = ca.vertcat(P, Q)
        Zd = ca.vertcat(Pd, Qd)
        fs = dom.field("fs", lambda k: _fs_moment(dom, fam, k, P, Q, L),
                       lambda pt: _fs_at(fam, pt, P, Q, L))
        if L_dot is None:
            fsd = dom.field("fs_dot", lambda k: ca.jtimes(_fs_moment(dom, fam, k, P, Q, L), Z, Zd),
                            lambda pt: ca.jtimes(_fs_at(fam, pt, P, Q, L), Z, Zd))
        else:
            fsd = dom.field("fs_dot", lambda k: _fs_rate_moment(dom, fam, k, P, Q, Pd, Qd, L, L_dot),
                            lambda pt: _fs_rate_at(fam, pt, P, Q, Pd, Qd, L, L_dot))
        p = p - fs * e1
        pdot = pdot - fsd * e1
    return p, pdot


def _fs_rate_moment(dom, fam, k, P, Q, Pd, Qd, L, L_dot):
    """int w x^k Dfs/Dt dx for a deploying beam.  With fs(x) = Z^T F(x) Z/(2L),
    F_ij(x) = int_0^x psi_i' psi_j' and a particle's x_dot = (L_dot/L)(1 - x):

        Dfs/Dt = Z^T F Z_dot / L - L_dot Z^T F Z / (2 L^2)
                 + (L_dot/(2 L^2)) Z^T psi'(x) psi'(x)^T Z (1 - x)."""
    Z, Zd = ca.vertcat(P, Q), ca.vertcat(Pd, Qd)
    fs = _fs_moment(dom, fam, k, P, Q, L)
    G = ca.DM(_convective_gram(fam, dom.wkeys[0], k[0]))
    conv = (ca.dot(P, ca.mtimes(G, P)) + ca.dot(Q, ca.mtimes(G, Q))) * L_dot / (2 * L ** 2)
    return ca.jtimes(fs, Z, Zd) - (L_dot / L) * fs + conv


def _fs_rate_at(fam, pt, P, Q, Pd, Qd, L, L_dot):
    """Dfs/Dt at the root (0) or the tip (1), where the convective term vanishes."""
    Z, Zd = ca.vertcat(P, Q), ca.vertcat(Pd, Qd)
    fs = _fs_at(fam, pt, P, Q, L)
    return ca.jtimes(fs, Z, Zd) - (L_dot / L) * fs


@functools.lru_cache(maxsize=None)
def _convective_gram(fam, wkey, k):
    """int w x^k (1 - x) psi_i' psi_j' dx (shapes.one_minus_x_gram)."""
    from ..core.continuum import _WEIGHTS
    w = shapes.Weight(_WEIGHTS[wkey]) * shapes.Weight([0] * k + [1])
    return shapes.one_minus_x_gram(fam, fam, power=1, da=1, db=1, weight=w)


def _fs_moment(dom, fam, k, P, Q, L):
    """int w x^k fs(x) dx with fs = 1/(2L) sum_ij (P_i P_j + Q_i Q_j) int_0^x phi_i' phi_j'
    (shapes.foreshortening_gram with weight x^k w)."""
    G = ca.DM(_fs_gram(fam, dom.wkeys[0], k[0]))
    return (ca.dot(P, ca.mtimes(G, P)) + ca.dot(Q, ca.mtimes(G, Q))) / (2 * L)


@functools.lru_cache(maxsize=None)
def _fs_gram(fam, wkey, k):
    from ..core.continuum import _WEIGHTS
    w = shapes.Weight(_WEIGHTS[wkey]) * shapes.Weight([0] * k + [1])
    return shapes.foreshortening_gram(fam, weight=w)


def _fs_at(fam, pt, P, Q, L):
    """fs at a material point: x = 0 (root) or 1 (tip), where
    int_0^1 phi_i' phi_j' = gram(fam, fam, 1, 1)."""
    if pt[0] == 0:
        return ca.SX(0)
    if pt[0] != 1:
        raise DomainError("foreshortening is evaluated at the root or the tip only")
    G = ca.DM(_tip_gram(fam))
    return (ca.dot(P, ca.mtimes(G, P)) + ca.dot(Q, ca.mtimes(G, Q))) / (2 * L)


@functools.lru_cache(maxsize=None)
def _tip_gram(fam):
    return shapes.gram(fam, fam, 1, 1)


def _tip_slopes(fam, P, Q, L, n):
    d1 = [float(v) for v in fam.values(np.array([1.0]), 1)[:, 0]]
    return (sum(d1[i] * P[i] for i in range(n)) / L, sum(d1[i] * Q[i] for i in range(n)) / L)


def _modal_damping(fam, n, zeta, rhoA, EI, L, qd):
    """Rayleigh function of modal damping ``zeta`` on the fixed-base modes.
    Only for the clamped-free eigenfunctions of a uniform beam, which *are*
    those modes (unit modal mass rhoA L, w_i = lambda_i^2 sqrt(EI/(rhoA L^4))):
    no eigensolver, so the constants are exact and deterministic.  Other
    bases: use Rayleigh damping (alpha_m, beta_k)."""
    if not isinstance(fam, shapes.ClampedFree):
        raise ModelDefinitionError("modal damping (zeta) needs the clamped_free shape family of a "
                                   "uniform beam; use Rayleigh damping alpha_m / beta_k instead")
    R = 0
    for i in range(n):
        lam = shapes.clamped_free_roots(n)[i]
        om = lam ** 2 * ca.sqrt(EI / (rhoA * L ** 4))
        R = R + zeta * om * rhoA * L * qd[i] ** 2
    return R
