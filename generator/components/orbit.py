"""Keplerian orbit, orbital frame, libration angles and gravity gradient
(Modi et al. 1983, AIAA 83-0432, sec. 2, 4.4, 4.6; the corrections of the
printed formulas and the textbook test references are in docs/orbit.md).

Frames (the paper's): the orbital frame X0 Y0 Z0 has its origin at the
mass centre C, **X0 the orbit normal, Y0 the local vertical** (from the
Earth's centre to C) and **Z0 the local horizontal** (along the orbital
velocity of a circular orbit).  It rotates about X0 at the true-anomaly rate
Omega = theta_dot, so ``C_oN = R_1(theta)`` (passive) from the inertial frame
whose Y axis points at perigee.  The body axes follow by roll gamma about Z0,
yaw beta about y', pitch alpha about x'' (:func:`libration`,
``kinematics.modi_libration``, eq. (1)), and the local vertical in body axes
is ``l = C_bo (0, 1, 0)`` = (sin g cos b, cos a cos g + sin a sin b sin g,
-sin a cos g + cos a sin b sin g).

Orbit (prescribed, eq. sec. 4.6 corrected): p = a (1 - e^2), R = p/(1 + e cos theta),
theta_dot = sqrt(mu/p^3) (1 + e cos theta)^2 = h/R^2,
theta_ddot = -2 theta_dot^2 e sin theta/(1 + e cos theta),
mu/R^3 = theta_dot^2/(1 + e cos theta).  Perigee at t = 0.

* time as the independent variable (:class:`KeplerOrbit`, ``independent="time"``):
  theta(t) from Kepler's equation M = n t = E - e sin E, solved by a fixed
  number of Newton steps (:data:`KEPLER_ITERATIONS`, Danby's starter
  E0 = M + 0.85 e sign(sin M), mean anomaly reduced to [-pi, pi)), then
  theta = E + 2 atan(beta sin E/(1 - beta cos E)), beta = e/(1 + sqrt(1 - e^2))
  (smooth, no quadrant branches).  All of it is SX, so the engine
  differentiates through it (Omega_dot) and it compiles to C.
* true anomaly theta as the independent variable (``independent="anomaly"``):
  the model's symbol ``m.t`` *is* theta; the physical time is the closed
  form t(theta) = (E - e sin E)/n with E = theta - 2 atan(beta sin theta/(1 + beta cos theta)).
  After the energies are written with physical rates, :func:`to_true_anomaly`
  changes the independent variable (see there).
* R_c and theta as coordinates (:class:`OrbitCoordinates`): T_orb = 1/2 M (R_dot^2 + R^2 theta_dot^2),
  V = -mu M/R, theta cyclic.

Gravity (MacCullagh, sec. 4.4 with its three corrections, docs/orbit.md):
U = -mu M/R - mu/(2R^3) tr I + 3 mu/(2R^3) l^T I l = -mu M/R + mu/(2R^3) (tr J - 3 l^T J l),
with I = tr(J) E - J the *full* inertia about C (products of inertia as
-int xy dm, eq. (6)), J = int r r^T dm; tr I is not constant here (it
changes with deflection and deployment) and is kept.
"""
from dataclasses import dataclass
import math

import casadi as ca

from ..core import kinematics
from ..core.errors import DomainError

#: Newton steps on Kepler's equation: from Danby's starter the error is below
#: 1e-15 after at most 8 steps for e <= 0.95 (tests/components/test_orbit.py); 12 leaves margin.
KEPLER_ITERATIONS = 12
INDEPENDENT = ("time", "anomaly")


def _beta(e):
    return e / (1 + ca.sqrt(1 - e ** 2))


def eccentric_from_mean(M, e, iterations=KEPLER_ITERATIONS):
    """Eccentric anomaly E with E - e sin E = M (Kepler's equation), for any
    real M: reduced to [-pi, pi), Danby's starter, ``iterations`` Newton steps."""
    k = ca.floor((M + math.pi) / (2 * math.pi))
    Mr = M - 2 * math.pi * k
    E = Mr + 0.85 * e * ca.sign(ca.sin(Mr))
    for _ in range(iterations):
        E = E - (E - e * ca.sin(E) - Mr) / (1 - e * ca.cos(E))
    return E + 2 * math.pi * k


def true_from_eccentric(E, e):
    """theta = E + 2 atan(beta sin E/(1 - beta cos E)): equivalent to
    tan(theta/2) = sqrt((1+e)/(1-e)) tan(E/2), continuous across revolutions."""
    b = _beta(e)
    return E + 2 * ca.atan(b * ca.sin(E) / (1 - b * ca.cos(E)))


def eccentric_from_true(theta, e):
    """Inverse of :func:`true_from_eccentric`, continuous across revolutions."""
    b = _beta(e)
    return theta - 2 * ca.atan(b * ca.sin(theta) / (1 + b * ca.cos(theta)))


@dataclass
class OrbitState:
    """Orbital quantities as SX expressions of the independent variable (and
    of the coordinates when the orbit is integrated)."""
    theta: ca.SX        # true anomaly
    theta_dot: ca.SX    # Omega = d theta/dt
    R: ca.SX            # orbit radius of the mass centre
    mu_R3: ca.SX        # mu / R^3
    time: ca.SX         # physical time (for deployment profiles)
    independent: str    # "time" | "anomaly"
    prescribed: bool


class KeplerOrbit(OrbitState):
    """A prescribed Keplerian orbit of eccentricity ``e``, gravitational
    parameter ``mu`` and semi-major axis ``a`` (SX parameters), perigee at
    t = 0, with ``independent`` "time" or "anomaly" (module docstring).
    Also: ``p`` semi-latus rectum, ``h`` orbital angular momentum per unit
    mass, ``n`` mean motion, ``E`` eccentric anomaly, ``theta_ddot``."""

    def __init__(self, m, e, mu, a, independent="time"):
        if independent not in INDEPENDENT:
            raise DomainError(f"option 'independent' must be one of {INDEPENDENT}, got {independent!r}")
        self.e, self.mu, self.a = e, mu, a
        self.p = a * (1 - e ** 2)
        self.n = ca.sqrt(mu / a ** 3)
        self.h = ca.sqrt(mu * self.p)
        if independent == "time":
            time = m.t
            self.E = eccentric_from_mean(self.n * m.t, e)
            theta = true_from_eccentric(self.E, e)
        else:
            theta = m.t
            self.E = eccentric_from_true(theta, e)
            time = (self.E - e * ca.sin(self.E)) / self.n
        k = 1 + e * ca.cos(theta)
        theta_dot = ca.sqrt(mu / self.p ** 3) * k ** 2
        super().__init__(theta=theta, theta_dot=theta_dot, R=self.p / k,
                         mu_R3=theta_dot ** 2 / k, time=time, independent=independent,
                         prescribed=True)
        self.theta_ddot = -2 * theta_dot ** 2 * e * ca.sin(theta) / k
        self.R_dot = self.h * e * ca.sin(theta) / self.p


class OrbitCoordinates(OrbitState):
    """R_c and theta as generalized coordinates ``<part>_R``, ``<part>_theta``
    (theta cyclic) of a spacecraft of total mass ``mass`` in the field
    ``mu``: adds T_orb = 1/2 M (R_dot^2 + R^2 theta_dot^2) and -mu M/R
    (eq. (12) T_orb and sec. 4.4).  Time is the independent variable."""

    def __init__(self, m, mass, mu, part="orbit"):
        R, Rd = m.coordinate(part, "R", "m", "orbit radius of the mass centre")
        th, thd = m.coordinate(part, "theta", "rad", "true anomaly (argument of latitude)", cyclic=True)
        self.R_dot = Rd
        self.coords = (R, th)
        self.speeds = (Rd, thd)
        m.add_kinetic_energy(0.5 * mass * (Rd ** 2 + R ** 2 * thd ** 2))
        m.add_potential_energy(-mu * mass / R)
        super().__init__(theta=th, theta_dot=thd, R=R, mu_R3=mu / R ** 3, time=m.t,
                         independent="time", prescribed=False)


@dataclass
class Libration:
    """Libration angles relative to the orbital frame (Modi eq. (1))."""
    gamma: ca.SX
    beta: ca.SX
    alpha: ca.SX
    rates: ca.SX        # (gamma_dot, beta_dot, alpha_dot)
    C_bo: ca.SX         # orbital -> body (passive)
    C_bN: ca.SX         # inertial -> body
    w: ca.SX            # body angular velocity, body axes
    l: ca.SX            # local vertical in body axes

    @property
    def coords(self):
        return ca.vertcat(self.gamma, self.beta, self.alpha)


def add_libration(m, orbit, part="body"):
    """Declare the libration angles ``<part>_gamma`` (roll about Z0),
    ``<part>_beta`` (yaw about y'), ``<part>_alpha`` (pitch about x'') as
    Lagrange coordinates and return the :class:`Libration` with the body
    rates of eq. (1) for the orbital rate ``orbit.theta_dot``."""
    g, gd = m.coordinate(part, "gamma", "rad", "roll about the local horizontal Z0 (first rotation)")
    b, bd = m.coordinate(part, "beta", "rad", "yaw about y' (second rotation)")
    a, ad = m.coordinate(part, "alpha", "rad", "pitch about x'' (third rotation)")
    rates = ca.vertcat(gd, bd, ad)
    C_bo, w = kinematics.modi_libration(g, b, a, rates, orbit.theta_dot)
    C_bN = ca.mtimes(C_bo, kinematics.rot(1, orbit.theta))
    return Libration(g, b, a, rates, C_bo, C_bN, w, local_vertical(C_bo))


def local_vertical(C_bo):
    """Direction cosines (l, m, n) of the local vertical Y0 in body axes."""
    return ca.mtimes(C_bo, ca.DM([0, 1, 0]))


def gravity_gradient(mu_R3, J, l):
    """MacCullagh's gravity-gradient potential from the second moment about
    C, ``J = int r r^T dm``: mu/(2R^3) (tr J - 3 l^T J l) (sec. 4.4)."""
    return 0.5 * mu_R3 * (ca.trace(J) - 3 * ca.dot(l, ca.mtimes(J, l)))


@dataclass(frozen=True)
class GravityGradient:
    """The gravity-gradient field on the parts of a vehicle whose mass
    centre stays at its frame's origin: ``mu_R3`` = mu/R^3 and ``l``, the unit
    local vertical in the frame's axes (expressions of the attitude and the
    time).  A component given it (``add_beam(..., gravity=)``) adds the
    MacCullagh potential of its own mass elements, :func:`gravity_gradient`
    of their second moment about the origin (Modi et al. 1983 sec. 4.4 with
    the centre-of-mass shift off: the vehicle's potential is then the sum of
    its parts')."""
    mu_R3: object
    l: object

    def potential(self, J):
        return gravity_gradient(self.mu_R3, J, self.l)

    def in_axes(self, C):
        """The same field in the axes ``C`` (columns in the frame's axes)."""
        return GravityGradient(self.mu_R3, ca.mtimes(ca.SX(C).T, ca.SX(self.l)))

    def tensor(self):
        """``Gamma = mu/(2R^3) (E - 3 l l^T)``: the potential is ``<Gamma, J>``."""
        l = ca.SX(self.l)
        return 0.5 * self.mu_R3 * (ca.SX.eye(3) - 3 * ca.mtimes(l, l.T))


def gravity_gradient_inertia(mu_R3, I, l):
    """The same from the inertia matrix I (products of inertia as -int xy dm):
    -mu/(2R^3) tr I + 3 mu/(2R^3) l^T I l (sec. 4.4, corrected)."""
    return -0.5 * mu_R3 * ca.trace(I) + 1.5 * mu_R3 * ca.dot(l, ca.mtimes(I, l))


def to_true_anomaly(m, theta_dot):
    """Make the true anomaly the independent variable of a model whose
    energies were written with physical time rates and whose symbol ``m.t``
    already stands for theta (``KeplerOrbit(..., independent="anomaly")``).

    With q_dot = theta_dot q' (q' = dq/dtheta, the new speeds) the action is
    int L dt = int L/theta_dot dtheta, so Hamilton's principle in theta has the
    Lagrangian L~(q, q', theta) = L(q, theta_dot q', t(theta))/theta_dot, and
    the engine's Lagrange equations in theta are exactly the time equations
    divided by theta_dot (Modi et al. 1983, the anomaly form of the
    equations; the transform is :meth:`Model.change_independent_variable`).
    ``m.independent`` becomes "theta" (the C/FMU exporters then know t means
    theta); energies reported by the model are the scaled T/theta_dot,
    V/theta_dot.  Lagrange coordinates only."""
    m.change_independent_variable(theta_dot, "theta")
    m.add_note("independent variable: true anomaly theta (d/dt = theta_dot d/dtheta); "
                   "speeds are d/dtheta, energies are T/theta_dot and V/theta_dot")
    return m
