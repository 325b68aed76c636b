"""Kirchhoff plate clamped along one edge, attached to a body.

Geometry (parent body axes): the clamped edge is centred at ``root``; the
plate's axes are the columns of ``axes = [a1 a2 a3]``: a1 along its length
(xi in [0, a], from the clamped edge), a2 across its width (zeta in
[-b/2, b/2]) and a3 normal to it.  The transverse deflection is a sum of
products (Modi et al. eq. (7))

    u(zeta, xi) = sum_mn H_mn phi_m(zeta/b + 1/2) psi_n(xi/a)

with free-free functions phi across the width (the two rigid ones
included) and clamped-free functions psi along the length.  A material
point sits at ``root + (xi - fs) a1 + zeta a2 + u a3`` with the second-order
foreshortening ``fs = 1/2 int_0^xi u_xi^2``; kinetic energy
``1/2 int rho h |V|^2 dA`` and the Kirchhoff strain energy (Modi sec. 4.5)

    U = 1/2 D int [u_xixi^2 + 2 nu u_xixi u_zz + u_zz^2 + 2 (1 - nu) u_xiz^2] dA,
    D = E h^3 / (12 (1 - nu^2)),

are integrated by :mod:`generator.core.continuum` straight from this integrand, so
the Poisson term pairs psi_n'' phi_m with phi_r'' psi_s as the physics says
(the correction of the printed J^1 J^3 index order, which makes the
stiffness indefinite: docs/plate.md, "The printed strain energy, corrected").

Deployment along the length (Modi et al. sec. 4.2): ``a`` may be an
expression L(t) with rate ``a_dot``; psi_n is then scaled to the
instantaneous length, the material moves out at a_dot a1 and the
deflection's material rate is sum phi_m [H_dot_mn psi_n(x) + H_mn psi_n'(x)
(a_dot/a)(1 - x)] (slots ``("fam", phi, 0, m) x ("poly", (1, -1), psi, 1, n)``),
as for :func:`generator.components.beam.add_beam`.  Stowed material pays out from the
clamped edge: ``stowed_mass`` is a uniform line mass along the root edge
(kinetic energy and mass elements with its width-wise second moment
m b^2/12), so particle positions stay continuous.  The plate's mass
elements (:mod:`generator.components.deploy`) are returned under ``"elements"``.
"""
from dataclasses import dataclass
import functools

import casadi as ca
import numpy as np

from ..core import kinematics, shapes
from . import shared
from .beam import _deployment_rate, _rated, family as beam_family
from ..core.continuum import Domain, truncate
from .deploy import Assembly, Continuum, Deployment, Rigid
from ..core.errors import DomainError


@dataclass
class Plate:
    """What :func:`add_plate` registered: the deflection coordinates
    ``H[(i, j)]`` (width function i, length function j) and their speeds
    ``Hd``, the energies it added, its mass elements, whether it deploys and
    its deployment rate."""
    name: str
    H: dict
    Hd: dict
    T: ca.SX
    U: ca.SX
    elements: list
    deploying: bool
    a_dot: object = None


def add_plate(m, frame, name, *, a, b, rho_h, D, nu, root=(0, 0, 0), axes=None, modes_length=3,
              modes_width=3, stiffening=True, outputs=True, deployment=None, gravity=None, mass_centre=None):
    """Add a cantilever plate ``name`` to ``m``, clamped along its root edge
    on the body whose motion is ``frame`` (a
    :class:`~generator.core.kinematics.Frame`).  Coordinates
    ``<name>_h<m>_<n>`` (width function m, length function n).  Deploying
    plate: ``a`` an expression of ``m.t`` and ``deployment`` a
    :class:`~generator.components.deploy.Deployment` (rate da/dt, stowed
    mass along the root edge; module docstring).  ``gravity``: a
    :class:`~generator.components.orbit.GravityGradient`, the plate's own
    gravity-gradient potential; ``mass_centre``: a
    :class:`~generator.components.deploy.MassCentreShift`, its terms and
    shares of the shifting mass centre.  Returns the :class:`Plate`."""
    for k, v in (("modes_length", modes_length), ("modes_width", modes_width)):
        if not isinstance(v, int) or isinstance(v, bool) or v < 1:
            raise DomainError(f"plate {name!r}: {k} must be an integer >= 1, got {v!r}")
    since = len(m.lagrange_coordinates)
    dep = deployment or Deployment()
    psi = beam_family("clamped_free", modes_length)
    phi = shapes.FreeFree(modes_width) if modes_width not in _FF else _FF[modes_width]
    _FF[modes_width] = phi
    axes = kinematics.axes_matrix(axes)
    root = ca.vertcat(*root) if isinstance(root, (list, tuple)) else root
    H, Hd = {}, {}
    for i in range(modes_width):
        for j in range(modes_length):
            H[i, j], Hd[i, j] = m.coordinate(name, f"h{i + 1}_{j + 1}", "m",
                                             f"{name} deflection, width function {i + 1} x length function {j + 1}")
    keys = sorted(H)
    small = ca.vertcat(*[H[k] for k in keys], *[Hd[k] for k in keys])
    a_dot = dep.rate
    deploying = a_dot is not None or ca.depends_on(ca.SX(a), m.t)
    if deploying:
        a_dot = _deployment_rate(m, name, a, a_dot)
    dom = Domain(f"{name}_rho", [None, None])          # (zeta, xi) dims, uniform
    p, pdot = _fields(dom, H, Hd, keys, phi, psi, a, b, stiffening, a_dot if deploying else None)
    wA = ca.mtimes(axes.T, frame.w)
    vO = ca.DM.zeros(3) if frame.v is None else ca.mtimes(axes.T, frame.v)
    V = ca.cross(wA, ca.mtimes(axes.T, root) + p) + pdot + vO
    T = rho_h * a * b * dom.integrate(truncate(0.5 * ca.dot(V, V), small, 2, dom.field_symbols))
    placed = root if frame.r is None else frame.r + root
    elements = [Continuum(f"{name} material", dom, rho_h * a * b, placed + ca.mtimes(axes, p),
                          ca.mtimes(axes, V), small)]
    if dep.stowed_mass is not None:
        T = T + _stowed_part(name, dep.stowed_mass, frame, b, axes, root, placed, wA, vO, elements)
    U = _strain_energy(name, H, keys, phi, psi, a, b, D, nu)
    if gravity is not None:
        U = U + gravity.potential(Assembly(elements).second_moment())
    T, U, shares = shared.mass_centre_terms(name, frame, mass_centre, elements, T, U)
    eta, eta_dot = shared.own_coordinates(m, since)
    local = shared.local_builder(
        m, frame, add_plate, dict(a=a, b=b, rho_h=rho_h, D=D, nu=nu, root=root,
             deployment=_rated(deploying, a_dot, dep), gravity=gravity, mass_centre=mass_centre),
        dict(modes_length=modes_length, modes_width=modes_width, stiffening=stiffening, outputs=False), axes=axes)
    m.add_instance(name, T, U, 0, eta=eta, eta_dot=eta_dot, frame_w=frame.w, local=local, **shares)
    if outputs:
        tip = psi.values(np.array([1.0]), 0)[:, 0]
        mid = phi.values(np.array([0.5]), 0)[:, 0]
        m.add_output(f"{name}_tip_mid", sum(float(mid[i] * tip[j]) * H[i, j] for (i, j) in keys), "m",
                     f"{name} deflection at the middle of the free edge")
    m.part(name, "Kirchhoff plate", f"{modes_width} x {modes_length} product functions"
           + (", deploying" if deploying else ""))
    return Plate(name, H, Hd, T, U, elements, deploying, a_dot)


def _fields(dom, H, Hd, keys, phi, psi, a, b, stiffening, a_dot):
    """Position p and relative (material) velocity p_dot of a plate point in
    plate axes, in slots; with ``a_dot`` the convective terms of a deploying
    plate (module docstring)."""
    one = ("mono", 0)
    e1, e2, e3 = ca.DM([1, 0, 0]), ca.DM([0, 1, 0]), ca.DM([0, 0, 1])
    p = a * dom.slot(one, ("mono", 1)) * e1 + b * (dom.slot(("mono", 1), one) - 0.5) * e2
    pdot = ca.DM.zeros(3) if a_dot is None else a_dot * e1
    for (i, j) in keys:
        s = dom.slot(("fam", phi, 0, i), ("fam", psi, 0, j))
        p = p + s * H[i, j] * e3
        pdot = pdot + s * Hd[i, j] * e3
        if a_dot is not None:
            c = dom.slot(("fam", phi, 0, i), ("poly", (1, -1), psi, 1, j))    # phi_i (1 - x) psi_j'
            pdot = pdot + c * (a_dot / a) * H[i, j] * e3
    if stiffening:
        hv = ca.vertcat(*[H[k] for k in keys])
        hd = ca.vertcat(*[Hd[k] for k in keys])

        def moment(k):
            K = ca.DM(np.kron(_gram_cached(phi, k[0], "prod"), _gram_cached(psi, k[1], "fs")))
            return ca.dot(hv, ca.mtimes(K, hv)) / (2 * a)
        fs = dom.field("fs", moment)
        if a_dot is None:
            fsd = dom.field("fs_dot", lambda k: ca.jtimes(moment(k), hv, hd))
        else:
            def rate_moment(k):
                """int x^k Dfs/Dt: the beam's three terms (beam._fs_rate_moment)."""
                K = ca.DM(np.kron(_gram_cached(phi, k[0], "prod"), _gram_cached(psi, k[1], "conv")))
                conv = ca.dot(hv, ca.mtimes(K, hv)) * a_dot / (2 * a ** 2)
                return ca.jtimes(moment(k), hv, hd) - (a_dot / a) * moment(k) + conv
            fsd = dom.field("fs_dot", rate_moment)
        p = p - fs * e1
        pdot = pdot - fsd * e1
    return p, pdot


def _stowed_part(name, mass, frame, b, axes, root, placed, wA, vO, elements):
    """Kinetic energy of the undeployed material, a uniform line mass along
    the root edge (zeta in [-b/2, b/2]), recorded as a mass element."""
    e2 = ca.DM([0, 1, 0])
    Vs = ca.cross(wA, ca.mtimes(axes.T, root)) + vO
    a2 = ca.mtimes(axes, e2)
    Js = mass * b ** 2 / 12 * ca.mtimes(a2, a2.T)
    wr = ca.cross(wA, e2)
    elements.append(Rigid(f"{name} stowed part", mass, placed, ca.mtimes(axes, Vs), Js, frame.w))
    return 0.5 * mass * ca.dot(Vs, Vs) + 0.5 * mass * b ** 2 / 12 * ca.dot(wr, wr)


def _strain_energy(name, H, keys, phi, psi, a, b, D, nu):
    """Kirchhoff strain energy 1/2 D int (u_xx^2 + 2 nu u_xx u_zz + u_zz^2
    + 2 (1 - nu) u_xz^2) dA in the product functions."""
    ds = Domain(f"{name}_D", [None, None])

    def field(dz, dx):
        return sum(ds.slot(("fam", phi, dz, i), ("fam", psi, dx, j)) * H[i, j] for (i, j) in keys) \
            / (b ** dz * a ** dx)
    uxx, uzz, uxz = field(0, 2), field(2, 0), field(1, 1)
    return 0.5 * D * a * b * ds.integrate(uxx ** 2 + 2 * nu * uxx * uzz + uzz ** 2 + 2 * (1 - nu) * uxz ** 2)


_FF = {}


@functools.lru_cache(maxsize=None)
def _gram_cached(fam, k, kind):
    """int x^k f_i f_j ("prod", across the width) or int Wbar_k f_i' f_j'
    ("fs", the foreshortening Gram along the length with weight x^k)."""
    w = shapes.Weight([0] * k + [1])
    if kind == "conv":    # int x^k (1 - x) f_i' f_j' (the convective foreshortening rate)
        return shapes.one_minus_x_gram(fam, fam, power=1, da=1, db=1, weight=w)
    return shapes.gram(fam, weight=w) if kind == "prod" else shapes.foreshortening_gram(fam, weight=w)
