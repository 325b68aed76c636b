"""Large flexible solar arrays on a rotating array mount (Cherchas 1971 ch. II,
sec. 3.3-3.4, App. D).

Three ways to describe an array, all energy based:

1. **FRUSA** (the report's Hughes "Flexible Rolled-Up Solar Array"): two
   cantilevered STEM booms at the sheet edges (w = +-b), a solar-cell sheet
   tensioned (T_e per width) between the root roller and a tip cross-piece,
   and the cross-piece.  :func:`frusa_ritz` forms the fixed-base Ritz mass
   and stiffness matrices from the energies of sec. 2.4 / eq. (III.8):

   * boom bending ``1/2 J_b int x''^2`` in both planes and the boom preload
     ``-1/2 b T_e int x'^2`` (each boom carries the compression b T_e that
     balances the sheet tension on the cross-piece, eq. II.10);
   * sheet membrane energy ``1/2 T_e int int (dx2/dx1)^2 dA`` (tension along
     the booms only: eq. II.2 / II.8), which also gives the torsional
     stiffness of the tension moment (II.14);
   * lateral (in-plane) sheet bending as a wide beam with shear deformation
     and no rotary inertia (II.3, II.15-II.17): ``1/2 J_s int psi'^2 +
     1/2 K G_s int (x3' - psi)^2 + 1/2 P int x3'^2`` with
     ``J_s = E_s t_s (2b)^3/12``, ``K = 4/3 b t_s``, ``G_s = E_s/2(1+nu_s)``,
     ``P = 2 b T_e``; the end sections cannot rotate (the root roller is
     clamped, the cross-piece is held by the axially rigid booms);
   * kinetic energy of booms, sheet and cross-piece (uniform, mass m_xp).

   Fields: symmetric ``x2 = E(x1)`` on both booms and the sheet (sheet
   ``E0``), torsional ``x2 = +-M(x1)`` on the booms and ``(w/b) M0(x1)`` on
   the sheet, lateral ``x3 = V(x1)`` (sec. 2.4); the sheet's end deflection
   follows the cross-piece.  Boom functions: clamped-free beam
   eigenfunctions; sheet functions: x1/l (carried by the tip) plus
   sin(k pi x1/l).  The three families decouple in the fixed-base problem;
   :func:`frusa_frequencies` gives each family's frequencies and
   :func:`frusa_mode_data` the mass-normalised natural modes with the App. D
   mass integrals, computed deterministically (shapes.gram, mpmath
   eigen-solution, exactly rounded sums), so they may go into generated C.

2. **Mode data** (:class:`ModeData`, read from a JSON or CSV file by
   :func:`load_mode_data`): the mass, first and second moments of the
   undeformed array and, per mode, its frequency, ``int X dm``,
   ``int rho X^T dm`` and ``int X_i X_j^T dm`` (X_i the mode shape, rho the
   position in array axes), i.e. everything the kinetic energy
   ``1/2 int |w x (R + rho + u) + u_dot|^2 dm`` with ``u = sum eta_i X_i``
   needs, to second order in (eta, eta_dot) and exactly in w.
   :func:`add_modal_appendage` builds that energy (hybrid coordinates,
   Likins) with ``U = 1/2 sum omega_i^2 m_i eta_i^2``.

3. A **beam or plate** of :mod:`generator.components.beam` / :mod:`generator.components.plate`
   with the membrane and preload energies added by :func:`add_axial_preload`
   and :func:`add_membrane_tension`.

:func:`add_dual_spin_arrays` mounts two arrays (FRUSA or mode-data) on the
array mount of ``models/dual_spin.py``: array a along +d1, array b its image
under the half turn about the spin axis (so the pair is mass balanced); the
sheets contain the spin axis (sun-pointing about it), their normals along
+-d2.  The mount turns relative to the platform at the prescribed rate
``Omega_a`` (the report's sun-pointing rate, 2e-7 rad/s), a structural
parameter: at its default 0 (the report's linearization assumption c) the
mount is fixed and the coefficients are constant, otherwise they are
periodic.  :func:`add_beam_arrays` mounts two :func:`generator.components.beam.add_beam`
cantilevers instead (``array_data=beam`` of ``dual_spin``).  Array deformation carries no
foreshortening here (linear modal theory), so centrifugal stiffening is
absent; it is negligible at the slow platform and mount rates of a despun
section.  The centrifugal load on the undeformed arrays at the nominal rate
is balanced by a preload (``balance_rate``) so that the nominal motion is a
steady one.

Units: SI.  The report's FRUSA data are in lbf, lbm, ft and in
(:data:`REPORT_FRUSA` converts them).
"""
from dataclasses import dataclass

import casadi as ca
import numpy as np

from ..core import shapes
from .beam import family as beam_family
from ..core.kinematics import Frame
from .frusa import FrusaParams, REPORT_FRUSA, frusa_equivalent_beam, frusa_mode_data
from .mode_data import ModeData, load_mode_data


# ---------------------------------------------------------------------------
@dataclass
class Appendage:
    name: str
    eta: ca.SX
    eta_dot: ca.SX
    first_moment: ca.SX        # int u dm in carrier axes (moves the mass centre)
    rigid_inertia: ca.SX       # inertia of the undeformed appendage about the carrier origin
    data: ModeData = None
    T: ca.SX = 0


def _skew(v):
    return ca.vertcat(ca.horzcat(0, -v[2], v[1]), ca.horzcat(v[2], 0, -v[0]), ca.horzcat(-v[1], v[0], 0))


def rigid_inertia(data, root, axes):
    """Inertia matrix (carrier axes, about the carrier origin) of the
    undeformed appendage with root ``root`` (carrier axes) and axes ``axes``
    (columns: the appendage axes in carrier components)."""
    return _rigid_J(data.mass, ca.DM(data.first_moment), ca.DM(data.second_moment), root, axes)


def _rigid_J(mass, c, S, root, axes):
    """int (r.r E - r r^T) dm with r = R + rho, from the mass, first moment
    ``c`` and second moment ``S`` in appendage axes (numbers or SX)."""
    A = ca.SX(ca.DM(axes)) if not isinstance(axes, ca.SX) else axes
    R = ca.mtimes(A.T, root)
    rr = mass * ca.dot(R, R) + 2 * ca.dot(R, c) + ca.trace(S)
    outer = mass * ca.mtimes(R, R.T) + ca.mtimes(R, c.T) + ca.mtimes(c, R.T) + S
    J_A = rr * ca.SX.eye(3) - outer
    return ca.mtimes([A, J_A, A.T])


def rod_moments(L, rhoA, tip_mass=0):
    """(mass, first moment, second moment) in beam axes of a uniform rod of
    length ``L`` along x1 with a tip mass (numbers or SX)."""
    c = ca.vertcat(rhoA * L ** 2 / 2 + tip_mass * L, 0, 0)
    S = ca.SX.zeros(3, 3)
    S[0, 0] = rhoA * L ** 3 / 3 + tip_mass * L ** 2
    return rhoA * L + tip_mass, c, S


def add_modal_appendage(m, frame, name, *, data, root, axes, zeta=None, coupling=None,
                        balance_rate=None, stiffness_scale=None):
    """Hybrid-coordinate appendage ``name`` (coordinates ``<name>_eta1..n``) on
    the body whose motion is ``frame`` (a
    :class:`~generator.core.kinematics.Frame`, carrier axes), from the
    :class:`ModeData` ``data``.  ``root`` (carrier axes, may be an expression),
    ``axes`` (3x3, columns = appendage axes in carrier components, may depend
    on t).  Kinetic energy ``1/2 int |w x (R + rho + u) + u_dot|^2 dm``
    exactly from the mass integrals; ``U = 1/2 sum k omega_i^2 m_i
    eta_i^2`` (k = ``stiffness_scale``, default 1); modal damping ``zeta``;
    ``coupling`` scales the terms linear in the deformation (1: physical, 0:
    the rigid motion does not see the deformation -- the rigid-appendage
    limit with independent modal oscillators); ``balance_rate`` (angular
    velocity of the nominal motion, carrier axes): a preload that balances
    the centrifugal load on the undeformed appendage there."""
    data.check(f"appendage {name!r}")
    n = data.n
    eta, eta_d = zip(*[m.coordinate(name, f"eta{i + 1}", "kg^0.5*m",
                                    f"{name} modal coordinate {i + 1}"
                                    + (f" ({data.labels[i]})" if i < len(data.labels) else ""))
                       for i in range(n)])
    eta, eta_d = ca.vertcat(*eta), ca.vertcat(*eta_d)
    A = axes if isinstance(axes, ca.SX) else ca.SX(ca.DM(axes))
    root = ca.vertcat(*root) if isinstance(root, (list, tuple)) else ca.SX(root)
    eps = 1 if coupling is None else coupling

    def energy(wc, et, etd):
        wA = ca.mtimes(A.T, wc)
        R = ca.mtimes(A.T, root)
        W = _skew(wA)
        a0 = ca.cross(wA, R)
        c = ca.DM(data.first_moment)
        S = ca.DM(data.second_moment)
        T = 0.5 * data.mass * ca.dot(a0, a0) + ca.dot(a0, ca.mtimes(W, c)) \
            + 0.5 * ca.trace(ca.mtimes([W.T, W, S]))
        Ai = [et[i] * W + etd[i] * ca.SX.eye(3) for i in range(n)]
        lin = 0
        for i in range(n):
            lin = lin + ca.dot(a0, ca.mtimes(Ai[i], ca.DM(data.Xbar[i]))) \
                + ca.trace(ca.mtimes([W.T, Ai[i], ca.DM(data.rX[i]).T]))
        quad = 0
        for i in range(n):
            for j in range(n):
                D = data.XX[j, i]
                if np.any(D != 0):
                    quad = quad + 0.5 * ca.trace(ca.mtimes([Ai[i].T, Ai[j], ca.DM(D)]))
        return T + eps * lin + quad

    T = energy(frame.w, eta, eta_d)
    mi = data.modal_mass
    k = 1 if stiffness_scale is None else stiffness_scale
    U = 0.5 * k * sum(float(data.frequencies[i] ** 2 * mi[i]) * eta[i] ** 2 for i in range(n))
    if balance_rate is not None:
        w0 = ca.vertcat(*balance_rate) if isinstance(balance_rate, (list, tuple)) else ca.SX(balance_rate)
        z = ca.SX.zeros(n)
        e0 = ca.SX.sym("e0", n)
        g = ca.gradient(energy(w0, e0, z), e0)
        g = ca.substitute(g, e0, z)
        U = U + ca.dot(g, eta)
    m.add_kinetic_energy(T)
    m.add_potential_energy(U)
    if zeta is not None:
        m.add_dissipation(sum(zeta * float(data.frequencies[i] * mi[i]) * eta_d[i] ** 2 for i in range(n)))
    first = ca.mtimes(A, sum((ca.DM(data.Xbar[i]) * eta[i] for i in range(n)), ca.SX.zeros(3)))
    m.part(name, "modal appendage", f"{n} fixed-base modes ({data.source or 'mode data'})")
    return Appendage(name, eta, eta_d, first, None, data, T)


# ---------------------------------------------------------------------------
def add_axial_preload(m, beam, N):
    """Geometric stiffness of an axial load ``N`` (tension > 0) on a beam of
    :func:`generator.components.beam.add_beam` (both bending planes):
    ``1/2 N int (v'^2 + w'^2) dxi`` (e.g. the FRUSA boom preload
    N = -b T_e).  Returns the added energy."""
    G = ca.DM(shapes.gram(beam.fam, beam.fam, 1, 1))
    U = 0.5 * N / beam.L * (ca.dot(beam.P, ca.mtimes(G, beam.P)) + ca.dot(beam.Q, ca.mtimes(G, beam.Q)))
    m.add_potential_energy(U)
    return U


def add_membrane_tension(m, plate, Te, a, b, modes_length, modes_width):
    """Membrane energy ``1/2 T_e int int u_xi^2 dA`` of a plate of
    :func:`generator.components.plate.add_plate` tensioned along its length (the FRUSA
    sheet): with u = sum H_mn phi_m(zeta/b + 1/2) psi_n(xi/a) it is
    ``1/2 T_e (b/a) sum H_mn H_rs G^phi_mr G'^psi_ns``."""
    from . import plate as plate_mod
    psi = beam_family("clamped_free", modes_length)
    phi = plate_mod._FF.get(modes_width) or shapes.FreeFree(modes_width)
    Gphi = shapes.gram(phi)
    Gpsi = shapes.gram(psi, psi, 1, 1)
    H = plate.H
    keys = sorted(H)
    K = np.kron(Gphi, Gpsi)
    h = ca.vertcat(*[H[k] for k in keys])
    U = 0.5 * Te * b / a * ca.dot(h, ca.mtimes(ca.DM(K), h))
    m.add_potential_energy(U)
    return U


# ---------------------------------------------------------------------------
@dataclass
class DualSpinArrays:
    """What :func:`add_dual_spin_arrays` built: the two appendages, their rigid
    inertia (platform axes, t = 0), the first moment of their deformation,
    the C2 pairs of states and the homotopy entries of the nutation."""
    arrays: list
    rigid_inertia: ca.SX
    first_moment: ca.SX
    pairs: list
    even: list
    odd: list
    homotopy: dict


#: default array root distance from the spin axis and station on it (m)
DEFAULT_ROOT, DEFAULT_STATION = 1.3, 1.5


def dual_spin_array_data(m, modes=4, data="frusa"):
    """The mode data of the two arrays of :func:`add_dual_spin_arrays`: for
    ``data="frusa"`` the report's FRUSA with its properties declared as
    structural parameters ``array_length`` ... ``array_m_xp`` of ``m``
    (they feed the deterministic eigen-solution), else the mode-data file
    ``data`` (JSON or CSV).  ``modes`` lowest modes per array."""
    if data == "frusa":
        d = REPORT_FRUSA
        vals = {}
        for k, unit, doc in (("array_length", "m", "FRUSA array length"),
                             ("array_half_width", "m", "FRUSA sheet half width b (booms at +-b)"),
                             ("array_J_b", "N*m^2", "FRUSA boom flexural stiffness"),
                             ("array_rho_b", "kg/m", "FRUSA boom mass per length"),
                             ("array_sigma_s", "kg/m^2", "FRUSA sheet mass per area"),
                             ("array_T_e", "N/m", "FRUSA sheet tension per width"),
                             ("array_E_s", "Pa", "FRUSA sheet Young's modulus"),
                             ("array_t_s", "m", "FRUSA sheet thickness"),
                             ("array_nu_s", "1", "FRUSA sheet Poisson ratio"),
                             ("array_m_xp", "kg", "FRUSA cross-piece mass")):
            field_ = k[len("array_"):]
            dom = ">=0" if field_ in ("m_xp", "T_e") else ">0"
            vals[field_] = m.structural(k, getattr(d, field_), unit, doc, dom)
        return frusa_mode_data(FrusaParams(**vals).check(), modes)
    return load_mode_data(str(data)).truncated(modes)


def pair_axes(sign):
    """Axes of array a (sign +1, along +d1) or b (-1, its half-turn image) in
    mount components: columns x1 (along the array), x2 (sheet normal), x3
    (across the sheet, parallel to the spin axis)."""
    return ca.DM([[sign, 0, 0], [0, sign, 0], [0, 0, 1]])


def pair_inertia(data, root=DEFAULT_ROOT, station=DEFAULT_STATION):
    """Inertia matrix (mount axes, about the vehicle centre) of the undeformed
    pair of arrays (``data``: :class:`ModeData`, or (mass, first moment,
    second moment) in array axes), floats when everything is a number."""
    mass, c, S = (data.mass, ca.DM(data.first_moment), ca.DM(data.second_moment)) \
        if isinstance(data, ModeData) else data
    J = 0
    for sgn in (1.0, -1.0):
        J = J + _rigid_J(mass, c, S, ca.vertcat(sgn * root, 0, station), pair_axes(sgn))
    J = ca.SX(J)
    return J if ca.symvar(J) else np.array(ca.evalf(J), float)


def _mount(m, w, Oa):
    """(C_PM(t), w_M): the mount's DCM to platform axes after gamma = Oa t and
    its angular velocity in mount axes."""
    if Oa == 0:
        return ca.SX.eye(3), w
    gamma = Oa * m.t
    c, s = ca.cos(gamma), ca.sin(gamma)
    C_PM = ca.vertcat(ca.horzcat(c, -s, 0), ca.horzcat(s, c, 0), ca.horzcat(0, 0, 1))
    return C_PM, ca.mtimes(C_PM.T, w) + Oa * ca.DM([0, 0, 1])


def _mount_parameters(m):
    r = m.parameter("array_root", DEFAULT_ROOT, "m", "distance of the array roots from the spin axis", ">=0")
    h = m.parameter("array_station", DEFAULT_STATION, "m", "station of the array roots on axis 3")
    # structural: at 0 (the report's assumption c) the mount is fixed and the
    # linearization has constant coefficients; otherwise they are periodic
    Oa = m.structural("Omega_a", 0.0, "rad/s", "array mount rate relative to the platform (sun pointing)")
    zeta = m.parameter("array_zeta", 0.0, "1", "modal damping ratio of the array modes", ">=0")
    return r, h, Oa, zeta



def add_beam_arrays(m, frame, *, modes=2, platform_rate=0):
    """Two solar arrays as :func:`generator.components.beam.add_beam` cantilevers (clamped-
    free functions, foreshortening, modal damping) on the array mount, with
    the axial load energy of :func:`add_axial_preload`.  Runtime parameters
    ``array_L``, ``array_rhoA``, ``array_EI_out`` (toward the sheet normal
    x2), ``array_EI_in`` (toward x3, in the sheet plane), ``array_tip_mass``,
    ``array_preload`` (net axial load, tension > 0) with the defaults of
    :func:`frusa_equivalent_beam`, and the mount parameters of
    :func:`add_dual_spin_arrays`.  ``frame``: the platform's
    :class:`~generator.core.kinematics.Frame`.  Returns a :class:`DualSpinArrays`."""
    from .beam import Damping, Section, TipBody, add_beam
    w = frame.w
    d = frusa_equivalent_beam()
    L = m.parameter("array_L", d["L"], "m", "array (beam) length", ">0")
    rhoA = m.parameter("array_rhoA", d["rhoA"], "kg/m", "array mass per length", ">0")
    EIo = m.parameter("array_EI_out", d["EI_out"], "N*m^2", "array bending stiffness toward the sheet normal",
                      ">0")
    EIi = m.parameter("array_EI_in", d["EI_in"], "N*m^2", "array bending stiffness in the sheet plane", ">0")
    mt = m.parameter("array_tip_mass", d["tip_mass"], "kg", "array tip (cross-piece) mass", ">=0")
    N = m.parameter("array_preload", d["preload"], "N", "net axial load on each array (tension > 0)")
    r, h, Oa, zeta = _mount_parameters(m)
    C_PM, w_M = _mount(m, w, Oa)
    out, J, first, pairs = [], ca.SX.zeros(3, 3), ca.SX.zeros(3), []
    fam = None
    for name, sgn in (("array_a", 1.0), ("array_b", -1.0)):
        axes_M = pair_axes(sgn)
        beam = add_beam(m, Frame(w_M, name="array mount"), name, L=L, section=Section(rhoA, EIo, EIi),
                        root=(sgn * r, 0, h), axes=axes_M, modes=modes, tip=TipBody(mass=mt),
                        damping=Damping(zeta=zeta), outputs=False)
        add_axial_preload(m, beam, N)
        fam = beam.fam
        mom = ca.DM(shapes.moment(fam, 0))
        tip = ca.DM(fam.values(np.array([1.0]), 0)[:, 0])
        u = (rhoA * L * ca.dot(mom, beam.P) + mt * ca.dot(tip, beam.P)) * ca.DM([0, 1, 0]) \
            + (rhoA * L * ca.dot(mom, beam.Q) + mt * ca.dot(tip, beam.Q)) * ca.DM([0, 0, 1])
        first = first + ca.mtimes([C_PM, axes_M, u])
        mass, c, S = rod_moments(L, rhoA, mt)
        J = J + _rigid_J(mass, c, S, ca.vertcat(sgn * r, 0, h), axes_M)
        out.append(beam)
    for k in ("y", "z"):           # add_beam's bending coordinates <beam>_y<i>, <beam>_z<i>
        for i in range(modes):
            pairs.append((f"array_a_{k}{i + 1}", f"array_b_{k}{i + 1}"))
            pairs.append((f"array_a_{k}{i + 1}_dot", f"array_b_{k}{i + 1}_dot"))
    return DualSpinArrays(out, J, first, pairs, [], [], {"array_zeta": ("linear",),
                                                        "array_EI_out": ("rigid", EIo),
                                                        "array_EI_in": ("rigid", EIi)})


def add_dual_spin_arrays(m, frame, data, *, platform_rate=0):
    """Two solar arrays with mode data ``data`` (:func:`dual_spin_array_data`)
    on the sun-pointing array mount of a dual-spin vehicle (module
    docstring).  Declares the runtime parameters ``array_root`` (distance of
    the array roots from the spin axis), ``array_station`` (their station on
    axis 3), ``array_zeta`` (modal damping ratio) and ``array_coupling`` (1
    physical, 0 the rigid-array limit), and the structural mount rate
    ``Omega_a`` (0: a fixed mount, constant coefficients).  ``frame``: the
    platform's :class:`~generator.core.kinematics.Frame`.  Returns a
    :class:`DualSpinArrays`."""
    md, w = data, frame.w
    r, h, Oa, zeta = _mount_parameters(m)
    eps = m.parameter("array_coupling", 1.0, "1",
                      "scale of the deformation-rigid motion coupling (1 physical, 0 rigid arrays)", ">=0")
    C_PM, _ = _mount(m, w, Oa)
    w_mount = w + Oa * ca.DM([0, 0, 1])
    out = []
    J = ca.SX.zeros(3, 3)
    first = ca.SX.zeros(3)
    for name, sgn in (("array_a", 1.0), ("array_b", -1.0)):
        axes_M = pair_axes(sgn)
        axes = ca.mtimes(C_PM, ca.SX(axes_M))
        root = ca.mtimes(C_PM, ca.vertcat(sgn * r, 0, h))
        app = add_modal_appendage(m, Frame(w_mount, name="array mount"), name, data=md, root=root, axes=axes,
                                  zeta=zeta, coupling=eps,
                                  balance_rate=ca.vertcat(0, 0, platform_rate + Oa))
        app.rigid_inertia = rigid_inertia(md, ca.vertcat(sgn * r, 0, h), axes_M)
        J = J + app.rigid_inertia
        first = first + app.first_moment
        out.append(app)
    n = md.n
    pairs = []
    for i in range(n):
        pairs.append((f"array_a_eta{i + 1}", f"array_b_eta{i + 1}"))
        pairs.append((f"array_a_eta{i + 1}_dot", f"array_b_eta{i + 1}_dot"))
    return DualSpinArrays(out, J, first, pairs, [], [], {"array_zeta": ("linear",),
                                                        "array_coupling": ("linear",)})
