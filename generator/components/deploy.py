"""Deploying appendages: length profiles, mass bookkeeping and the shifting
centre of mass (Modi et al. 1983, AIAA 83-0432, eqs. (2), (5), (6) and
sec. 4.1-4.2; docs/deploy.md).

Length profiles
    :func:`deployment_profile` returns a :class:`Profile`: L, L_dot, L_ddot as SX
    expressions of a *time* expression (``m.t``, or t(theta) when the true
    anomaly is the independent variable).  Kinds: ``constant_rate``
    (L0 -> L1 at constant speed over t_deploy), ``exponential``
    (L = L0 exp(c t), c = ln(L1/L0)/t_deploy), ``s_curve`` (quintic
    minimum-jerk blend: L_dot and L_ddot vanish at both ends) and
    ``constant`` (L0).  After t_deploy the length is L1.  The profiles are
    right-continuous: at t = 0 the deployment is under way (the initial
    state is the deploying one), before t = 0 the length is L0.  The
    ``constant_rate`` and ``exponential`` profiles stop impulsively at
    t_deploy (L_dot jumps, L_ddot is a delta): ``Profile.breakpoints`` lists
    that time, the model declares it in ``Model.breakpoints`` and
    :func:`generator.analysis.simulate.simulate` keeps the generalized momenta
    continuous across it.  Users of the exported C functions must stop their
    integrator there and apply the same jump; ``s_curve`` needs none.

Mass bookkeeping (eq. (2))
    Each appendage records its *mass elements*: :class:`Continuum` (the
    deployed material, an integral over a :class:`~generator.core.continuum.Domain`)
    and :class:`Rigid` (tip masses, the undeployed stowed part, the central
    body).  Stowed material pays out from the root: the undeployed part is a
    rigid element *at the root* whose mass decreases as rho A (L_total - L(t)),
    so a particle's position is continuous when it leaves the stowed part.
    Then the rate of the first moment equals the mass-weighted particle
    velocity, the cross term R_c_dot . int (dr/dt) dm of eq. (12) vanishes
    identically and, with gravity off, the total angular momentum is exactly
    conserved during any prescribed deployment (the mechanism's reaction at
    the root has no moment about it).  The deployment itself is not
    conservative: the mechanism does work.

Shifting centre of mass (eq. (5))
    :class:`Assembly` sums the elements about the reference point O_r (the
    centre of mass of the central body): mass M, first moment S = int r dm,
    velocity moment P = int V dm, second moment J = int r r^T dm and angular
    momentum int r x V dm.  The body axes have their origin at the
    instantaneous mass centre C, c = S/M, which is eliminated algebraically:

        T = T_O - 1/2 M |V_c|^2,   V_c = P/M   (Koenig),
        J_C = J_O - M c c^T,   I_C = tr(J_C) E - J_C   (eq. (6)),
        H_C = H_O - M c x V_c,

    all truncated consistently to second order in the deformation.  With
    ``cm_shift=False`` the correction is dropped (C fixed at O_r).
"""
from dataclasses import dataclass, field

import casadi as ca

from ..core.continuum import truncate
from ..core.errors import DomainError, ModelDefinitionError

PROFILES = ("constant_rate", "exponential", "s_curve", "constant")


@dataclass(frozen=True)
class Deployment:
    """How an appendage (beam or plate) deploys: ``rate`` is dL/dt of its
    length (differentiated from L(t) when omitted and the independent
    variable is time; ``0`` drops the deployment-rate terms while L still
    varies), ``stowed_mass`` the mass of the undeployed part, a point mass at
    the root (Modi et al. 1983 sec. 4.2)."""
    rate: object = None
    stowed_mass: object = None


@dataclass
class Profile:
    """A prescribed deployment: ``L``, ``L_dot`` (dL/dt), ``L_ddot`` as SX
    expressions of the time expression the profile was built on, and the
    ``breakpoints`` (times, expressions of parameters) where L_dot jumps."""
    kind: str
    L: ca.SX
    L_dot: ca.SX
    L_ddot: ca.SX
    breakpoints: tuple = ()


def deployment_profile(kind, time, L0, L1=None, t_deploy=None):
    """The deployment profile ``kind`` (one of :data:`PROFILES`) as a function
    of the time expression ``time`` (SX), from ``L0`` to ``L1`` over
    ``t_deploy`` (expressions of parameters).  L_dot and L_ddot are the exact
    derivatives (piecewise closed forms, differentiated with CasADi)."""
    if kind not in PROFILES:
        raise DomainError(f"unknown deployment profile {kind!r}: use one of {', '.join(PROFILES)}")
    tau = ca.SX.sym("tau")
    if kind == "constant":
        L = ca.SX(L0) + 0 * tau
    else:
        if L1 is None or t_deploy is None:
            raise ModelDefinitionError(f"deployment profile {kind!r} needs L1 and t_deploy")
        # normalised time; only the branch 0 <= tau < t_deploy uses it, where the
        # clamp from above is inactive (no tie, so its derivative is 1/t_deploy)
        s = ca.fmin(tau / t_deploy, 1)
        inside = ca.logic_and(tau >= 0, tau < t_deploy)          # right-continuous
        if kind == "constant_rate":
            L = L0 + (L1 - L0) * s
        elif kind == "exponential":
            L = L0 * ca.exp(ca.log(L1 / L0) * s)
        else:  # s_curve: 10 s^3 - 15 s^4 + 6 s^5
            L = L0 + (L1 - L0) * s ** 3 * (10 - 15 * s + 6 * s ** 2)
        # derivatives of the inside branch, zero outside (the clamp's derivative)
        L = ca.if_else(inside, L, ca.if_else(tau <= 0, L0, L1))
    Ld = ca.jacobian(L, tau)
    Ldd = ca.jacobian(Ld, tau)
    out = ca.substitute([L, Ld, Ldd], [tau], [ca.SX(time)])
    jumps = (t_deploy,) if kind in ("constant_rate", "exponential") else ()
    return Profile(kind, *out, breakpoints=jumps)


def stowed_mass(density, L_total, L, L_frozen=None):
    """Mass of the undeployed (stowed) part, ``density (L_total - L)``; with
    ``L_frozen`` (the ``inertia_change=off`` approximation) it is held at
    ``density (L_total - L_frozen)``."""
    return density * (L_total - (L if L_frozen is None else L_frozen))


# ----- mass elements ---------------------------------------------------------------
@dataclass
class Continuum:
    """Deployed material: ``int f(r, V) dm = scale * int_[0,1]^d w f`` over the
    domain ``dom`` (slots), ``r``, ``V`` the position and inertial velocity
    relative to O_r in body axes as slot expressions, ``small`` the
    deformation coordinates and rates (truncation to second order)."""
    name: str
    dom: object
    scale: ca.SX
    r: ca.SX
    V: ca.SX
    small: ca.SX

    def integral(self, f):
        """int f(r, V) dm for ``f`` a function of (r, V) -> SX."""
        e = truncate(f(self.r, self.V), self.small, 2, self.dom.field_symbols)
        return self.scale * self.dom.integrate(e)

    def mass(self):
        return self.scale * self.dom.integrate(ca.SX(1))


@dataclass
class Rigid:
    """A rigid element: ``mass`` with its centroid at ``r`` moving at ``V``
    (body axes, relative to O_r) and second moment ``J`` about its own centroid
    (int rho rho^T dm, 3x3; zero for a point mass), rotating with ``w``."""
    name: str
    mass: ca.SX
    r: ca.SX
    V: ca.SX
    J: ca.SX = None
    w: ca.SX = None
    small: ca.SX = field(default_factory=lambda: ca.SX(0, 1))

    def integral(self, f):
        return self.mass * truncate(f(self.r, self.V), self.small, 2)

    def second_moment_own(self):
        return ca.SX.zeros(3, 3) if self.J is None else ca.SX(self.J)


def rigid_element(name, mass, inertia, w):
    """The central rigid body as a :class:`Rigid` element at O_r: ``inertia``
    (3x3 about its centre of mass) gives J = 1/2 tr(I) E - I."""
    I = ca.SX(inertia)
    J = 0.5 * ca.trace(I) * ca.SX.eye(3) - I
    return Rigid(name, mass, ca.SX.zeros(3), ca.SX.zeros(3), J, w)


def _sym3(J):
    return 0.5 * (J + J.T)


class Assembly:
    """The spacecraft's mass elements and its centre-of-mass bookkeeping
    (module docstring).  ``small``: every deformation coordinate and rate."""

    def __init__(self, elements=(), small=()):
        self.elements = list(elements)
        self._small = list(small)

    def add(self, *elements):
        self.elements.extend(elements)

    def add_small(self, *syms):
        self._small.extend(syms)

    @property
    def small(self):
        syms = []
        for e in self.elements:
            syms += [e.small[i] for i in range(e.small.numel())]
        syms += [s[i] for s in self._small for i in range(ca.SX(s).numel())]
        seen, out = set(), []
        for s in syms:
            if s.name() not in seen:
                seen.add(s.name())
                out.append(s)
        return ca.vertcat(*out) if out else ca.SX(0, 1)

    def _trunc(self, e):
        e = ca.SX(e)
        return ca.reshape(truncate(ca.vec(e), self.small, 2), e.size1(), e.size2())

    # -- about O_r --------------------------------------------------------------
    def mass(self):
        """Total mass M = sum of the element masses (eq. (2))."""
        total = ca.SX(0)
        for e in self.elements:
            total = total + (e.mass() if isinstance(e, Continuum) else e.mass)
        return total

    def first_moment(self):
        """S = int r dm about O_r (body axes)."""
        return self._vec(lambda r, V, k: r[k])

    def velocity_moment(self):
        """P = int V dm (inertial velocities relative to O_r's translation)."""
        return self._vec(lambda r, V, k: V[k])

    def _vec(self, f):
        out = []
        for k in range(3):
            out.append(sum((e.integral(lambda r, V: f(r, V, k)) for e in self.elements), ca.SX(0)))
        return ca.vertcat(*out)

    def second_moment(self):
        """J_O = int r r^T dm about O_r (3x3, symmetric)."""
        J = ca.SX.zeros(3, 3)
        for a in range(3):
            for b in range(a, 3):
                v = sum((e.integral(lambda r, V: r[a] * r[b]) for e in self.elements), ca.SX(0))
                J[a, b] = v
                J[b, a] = v
        for e in self.elements:
            if isinstance(e, Rigid):
                J = J + e.second_moment_own()
        return J

    def angular_momentum(self):
        """H_O = int r x V dm + sum I_own w (rigid elements' own spin)."""
        H = self._vec(lambda r, V, k: ca.cross(r, V)[k])
        for e in self.elements:
            if isinstance(e, Rigid) and e.J is not None:
                Jo = e.second_moment_own()
                Io = ca.trace(Jo) * ca.SX.eye(3) - Jo
                H = H + ca.mtimes(Io, e.w)
        return H

    def undeformed(self, w):
        """``(M, S0, n)``: the mass and, at zero deformation, the first moment
        and the velocity moment at ``w = 0`` (``w``: the frame rates, symbols)."""
        small = self.small
        S0 = truncate(self.first_moment(), small, 0)
        return self.mass(), S0, ca.substitute(truncate(self.velocity_moment(), small, 0), ca.SX(w), ca.SX.zeros(3))

    def mass_centre_shift(self, w, gravity=None):
        """The :class:`MassCentreShift` of these elements (the whole
        vehicle's, built before its appendages are coupled), ``w`` their
        frame's angular velocity (symbols), ``gravity`` a
        :class:`~generator.components.orbit.GravityGradient` or None."""
        return mass_centre_shift([(self, [ca.DM.eye(3)])], w, gravity)

    # -- about the instantaneous mass centre C --------------------------------------
    def about_mass_centre(self, cm_shift=True):
        """A :class:`MassCentre` with c, V_c, the kinetic-energy correction
        -1/2 M |V_c|^2, J_C, I_C and H_C (module docstring)."""
        M = self.mass()
        S, P = self.first_moment(), self.velocity_moment()
        J_O, H_O = self.second_moment(), self.angular_momentum()
        if not cm_shift:
            zero = ca.SX.zeros(3)
            I = ca.trace(J_O) * ca.SX.eye(3) - J_O
            return MassCentre(M, zero, zero, ca.SX(0), J_O, I, H_O)
        c, Vc = S / M, P / M
        T_corr = self._trunc(-0.5 * M * ca.dot(Vc, Vc))
        J = _sym3(self._trunc(J_O - M * ca.mtimes(c, c.T)))
        H = self._trunc(H_O - M * ca.cross(c, Vc))
        I = ca.trace(J) * ca.SX.eye(3) - J
        return MassCentre(M, c, Vc, T_corr, J, I, H)


def by_degree(e, small):
    """``(e0, e1, e2)``: the parts of ``e`` (of degree two or less in the
    symbols ``small``) of degree 0, 1 and 2."""
    e0 = truncate(e, small, 0)
    e1 = truncate(e, small, 1) - e0
    return e0, e1, e - e0 - e1


@dataclass(frozen=True)
class MassCentreShift:
    """The shifting mass centre as seen by one appendage (Modi et al. 1983
    eq. (5), docs/structured.md): the vehicle's total mass ``M``, its
    undeformed first moment ``S0`` about O_r and deployment velocity moment
    ``n`` (the undeformed velocity moment is ``P0 = w x S0 + n``), and, in a
    gravity-gradient field of tensor ``Gamma``, ``g0 = Gamma S0 / M``; frame
    axes, expressions of the time and the parameters (``g0`` also of the
    attitude).  From :meth:`Assembly.mass_centre_shift`.

    With ``S = S0 + S1 + S2`` and ``P = P0 + P1 + P2`` split by degree in the
    deformation, Koenig's correction and the inertia about the mass centre,
    truncated to second order, are exactly

        T_c = -|P0 + P1|^2/2M - P0 . P2/M
        V_c = -<Gamma, S0 S0^T>/M - 2 g0 . (S1 + S2) - <Gamma, S1 S1^T>/M.

    The appendage adds its terms of ``-P0 . P2_k/M`` and ``-2 g0 . (S1_k + S2_k)``
    and gives its shares ``z = P0_k + P1_k``, ``y = S1_k`` of the coupling
    (:meth:`generator.core.model.Model.add_coupling`, ``mass = M``,
    ``W = -2 Gamma/M``); the model adds ``-<Gamma, S0 S0^T>/M``."""
    M: object
    S0: object
    n: object
    g0: object = None

    def in_axes(self, C):
        """The same in the axes ``C`` (columns in the frame's axes)."""
        C = ca.SX(C)
        rot = (lambda a: None if a is None else ca.mtimes(C.T, ca.SX(a)))
        return MassCentreShift(self.M, rot(self.S0), rot(self.n), rot(self.g0))

    def terms(self, w, elements):
        """``(T, V, z, y)`` of the appendage whose mass elements are
        ``elements`` on a frame of angular velocity ``w`` (class docstring).
        ``S0``, ``n`` or ``g0`` None: identically zero (a symmetric vehicle),
        and so are their terms."""
        a = Assembly(elements)
        small = a.small
        S0k, S1k, S2k = by_degree(a.first_moment(), small)
        P0k, P1k, P2k = by_degree(a.velocity_moment(), small)
        T = V = ca.SX(0)
        if self.S0 is not None or self.n is not None:
            P0 = ca.SX.zeros(3) if self.S0 is None else ca.cross(ca.SX(w), ca.SX(self.S0))
            P0 = P0 if self.n is None else P0 + ca.SX(self.n)
            T = -ca.dot(P0, P2k) / self.M
        if self.g0 is not None:
            V = -2 * ca.dot(ca.SX(self.g0), S1k + S2k)
        return T, V, P0k + P1k, S1k


def mass_centre_shift(parts, w, gravity=None):
    """The :class:`MassCentreShift` of a vehicle made of ``parts``, pairs
    ``(assembly, rotations)``: the mass elements of one part in its own axes
    (frame rates ``w``, symbols) and the constant rotations of its copies
    (the identity for the central body).  One part stands for its copies, so
    that opposite copies cancel exactly: ``S0``, ``n``, ``g0`` that are then
    structurally zero (Modi's symmetric headline) are None, and so are their
    terms."""
    M, S0, n = ca.SX(0), ca.SX.zeros(3), ca.SX.zeros(3)
    for assembly, rotations in parts:
        m_a, s_a, n_a = assembly.undeformed(w)
        for C in rotations:
            M = M + m_a
            S0 = S0 + ca.mtimes(ca.SX(C), s_a)
            n = n + ca.mtimes(ca.SX(C), n_a)
    g0 = None if gravity is None else ca.mtimes(gravity.tensor(), S0) / M
    zero = (lambda a: None if a is None or ca.SX(a).is_zero() else a)
    return MassCentreShift(M, zero(S0), zero(n), zero(g0))


@dataclass
class MassCentre:
    """The system about its instantaneous mass centre C (eqs. (5), (6))."""
    M: ca.SX
    c: ca.SX            # C - O_r, body axes
    V_c: ca.SX          # its velocity relative to O_r's translation (w x c + c_dot)
    T_correction: ca.SX  # -1/2 M |V_c|^2
    J: ca.SX            # int r r^T dm about C
    I: ca.SX            # inertia matrix about C (products of inertia as -int xy dm)
    H: ca.SX            # angular momentum about C, body axes


__all__ = ["PROFILES", "Profile", "deployment_profile", "stowed_mass", "Continuum", "Rigid", "rigid_element",
           "Assembly", "MassCentre", "MassCentreShift", "by_degree", "mass_centre_shift"]
