"""Dual-spin spacecraft with energy dissipation and large flexible solar
arrays (Cherchas 1971, UTIAS report, supervised by P. C. Hughes).

Bodies (all energy-based parts, :mod:`generator`):

* the despun, earth-pointing **platform** (reference body): inertially
  referenced 3-2-1 angles (Cherchas's alpha_3, alpha_2, alpha_1) and body
  rates; nominal rate ``Omega_p`` about axis 3 (default 0, despun);
* the **rotor** on platform axis 3 (:func:`generator.components.rotor.add_rotor`),
  free, nominal rate ``Omega_r`` relative to the platform, bearing friction
  ``cb`` and the motor torque input ``T_motor`` (which holds ``cb Omega_r``
  in the steady motion);
* ``fuel=rotor``: the fuel bulk in a spherical cavity of the rotor
  (:func:`generator.components.fuel.add_fuel`), tilt in platform axes, boundary-layer
  coefficient ``cf``, cavity radius ``Rf`` and hollow ratio ``c_hollow``;
* ``damper=platform``: the pendulum nutation damper
  (:func:`generator.components.damper.add_pendulum_damper`) pivoted on the spin axis at
  station ``hd`` from the vehicle centre of mass, rod (``ld``) along +axis 3
  at rest, bob ``md``, springs ``kd`` and dampers ``cd`` on both angles;
* ``arrays=2``: two solar arrays on the sun-pointing array mount
  (:mod:`generator.components.arrays`): the report's FRUSA (``array_data=frusa``,
  ``array_modes`` fixed-base natural modes each, from the built-in Ritz
  model; its properties are structural parameters), an equivalent
  ``add_beam`` cantilever (``array_data=beam``, runtime parameters) or
  external mode data (``array_data=PATH`` of a JSON/CSV file).

Inertia conventions: ``I1``, ``I2`` are the total transverse inertias of the
whole vehicle about its nominal centre of mass, fuel and arrays included,
the damper bob excluded (its inertia comes from its own energy); ``I3`` is
the axial inertia of the despun section (platform, array mount, arrays);
``Is`` the rotor's axial inertia without the fuel; ``If``, ``Ift`` the fuel
body's own axial and transverse inertias about the cavity centre.  The
report's spin inertia is I_s = Is + If and its inertia ratio

    R = (Is + If) / sqrt(I1 I2)        (``R_ratio`` in sweeps)

(R = Is / sqrt(I1 I2) without fuel).  ``I12 I13 I23`` are the platform's
inertia-matrix products (entries of the inertia matrix, default 0);
non-zero ``I13``/``I23`` violate the report's mass-balance assumption d)
and couple spin and transverse motion (:func:`generator.analysis.dualspin.decoupling`
warns).  ``mass`` is the total vehicle mass, used for the barycentric
correction when parts move the mass centre (damper bob, arrays).

Units are SI.  The report works in slug-ft-lb (and lb-mass with g_c); every
default below is converted: 1 slug*ft^2 = 1.355818 kg*m^2,
1 lbf = 4.448222 N, 1 ft = 0.3048 m, 1 lbm = 0.45359237 kg.

Default vehicle: an Intelsat IV class dual-spinner (Hughes HS-353; the
first Intelsat IV flew on 26 Jan 1971 and Cherchas 1971 ch. I names it as
the large dual-spin communications satellite of the time).  Documented
(NASA, *Astronautics and Aeronautics, 1975*, chronology of 25 Sept 1975,
for INTELSAT-IVA F-1 of the same family): 238.2 cm in diameter, 698.5 cm
high, lift-off mass 1515 kg, orbital mass 825.5 kg; a rotating section
with the cylindrical solar array, batteries, the hydrazine positioning and
orientation system and the apogee motor, and a despun earth-oriented
platform with the repeater and antennas.  Hence ``mass = 825`` kg.  Not
documented in any source available here, hence *estimates* from that
geometry: ``I1 = 1150``, ``I2 = 1250`` kg*m^2 (the antenna farm is not
axisymmetric), ``I3 = 90`` kg*m^2 (despun section), ``Is = 600`` kg*m^2
(rotor: most of the mass on a 1.19 m radius drum), so R ~ 0.5: a prolate
dual-spinner that needs despun dissipation, as TACSAT I (1969) and the
Intelsat IV series did; the rotor rate 50 rpm is a typical Hughes spinner
rate, also an assumption.  The fuel (hydrazine, 80 kg, in a central
sphere of radius 0.35 m): If = Ift = 2/5 m R^2, cf = sqrt(rho mu varpi / 2)
at varpi = 2 rad/s (rho = 1004 kg/m^3, mu = 0.97e-3 Pa*s).  The damper
(2 kg bob on a 0.25 m rod at 1.2 m) is tuned to the rigid nutation
frequency of the vehicle without arrays (kd = md ld^2 w_n^2, w_n = 2.62
rad/s) with about the best cd (decay time 12 s with the default fuel).
The arrays are the report's FRUSA (ch. II, sec. 2.7):
length 18.2 ft, sheet 0.25 lbm/ft^2, width 6 ft, E_s = 7e6 psi, boom
0.1949 lbm/ft, nu_s = 0.4, J_b = 3.32e5 lbf*in^2, tension 3.12 lbf/ft
(:data:`generator.components.frusa.REPORT_FRUSA` for the conversions and the three
values the report does not give: half width, sheet thickness, cross-piece
mass).
"""
import math

import casadi as ca

from generator import (add_barycentric_correction, add_beam_arrays, add_dual_spin_arrays, add_fuel,
                       add_pendulum_damper, add_rotor, C2Parity, cavity_moments, dual_spin_array_data,
                       Frame, frusa_equivalent_beam, gyrostat_nutation, Model, NutationSpec, Option,
                       pair_inertia, rod_moments)

DESCRIPTION = ("dual-spin spacecraft (Cherchas 1971): despun platform, rotor, optional fuel, "
               "pendulum damper and flexible solar arrays")
OPTIONS = {
    "damper": Option("none", "pendulum nutation damper on the platform", choices=("none", "platform")),
    "fuel": Option("none", "fuel in a spherical cavity of the rotor", choices=("none", "rotor")),
    "arrays": Option(0, "number of flexible solar arrays on the array mount", choices=(0, 2)),
    "array_modes": Option(4, "fixed-base modes kept per array (lowest first)", minimum=1, maximum=50),
    "array_data": Option("frusa", "arrays: 'frusa' (the report's array, fixed-base modes of the built-in "
                         "Ritz model), 'beam' (add_beam cantilevers, array_modes functions per "
                         "direction) or the path of a JSON/CSV mode-data file (generator.components.arrays)"),
}

# Intelsat IV class defaults (module docstring), SI
RPM = 2 * math.pi / 60
HYDRAZINE = {"rho": 1004.0, "mu": 0.97e-3}         # kg/m^3, Pa*s at 20 C
#: the vehicle without arrays (the arrays' rigid inertia is added to I1 I2 I3 when arrays=2)
BUS = {"I1": 1150.0, "I2": 1250.0, "I3": 90.0, "Is": 600.0, "mass": 825.0}


class _Parity:
    """States even and odd under the half turn about the spin axis, the pairs
    swapped by it, and the homotopy of the nutation tracking (collected as
    the parts are added)."""

    def __init__(self):
        self.even = ["platform_th1", "platform_w3", "rotor_angle", "rotor_angle_dot"]
        self.odd = ["platform_th2", "platform_th3", "platform_w1", "platform_w2"]
        self.pairs = []
        self.homotopy = {"cb": ("linear",)}


def build(damper="none", fuel="none", arrays=0, array_modes=4, array_data="frusa"):
    m = Model("dual_spin", DESCRIPTION, {"damper": damper, "fuel": fuel, "arrays": arrays,
                                          "array_modes": array_modes, "array_data": array_data})
    m.part("platform", "rigid body", "despun section: platform (and array mount, arrays)")
    if arrays and array_data != "beam":
        array_data = dual_spin_array_data(m, array_modes, array_data)
    P = _parameters(m, arrays, array_data, need_mass=damper != "none" or arrays)
    platform = Frame.of(m.attitude("platform", "321"))
    w = platform.w
    J = ca.SX(3, 3)
    J[0, 0], J[1, 1], J[2, 2] = P["I1"], P["I2"], P["I3"]
    J[0, 1] = J[1, 0] = P["I12"]
    J[0, 2] = J[2, 0] = P["I13"]
    J[1, 2] = J[2, 1] = P["I23"]
    rotor = add_rotor(m, platform, "rotor", Is=P["Is"], friction=P["cb"], motor="T_motor")
    first_moment = ca.SX.zeros(3)
    x0 = {"platform_w3": P["Omega_p"], "rotor_angle_dot": P["Omega_r"]}
    par = _Parity()
    fuel_part = _add_fuel(m, platform, rotor, P, x0, par) if fuel == "rotor" else None
    if fuel_part is not None:
        J[0, 0] = J[0, 0] - fuel_part["Ift"]
        J[1, 1] = J[1, 1] - fuel_part["Ift"]
    bob = 0
    if damper == "platform":
        dmp, bob = _add_damper(m, platform, par)
        first_moment = first_moment + dmp.first_moment
    if arrays:
        sol = (add_beam_arrays(m, platform, modes=array_modes, platform_rate=P["Omega_p"])
               if array_data == "beam" else
               add_dual_spin_arrays(m, platform, array_data, platform_rate=P["Omega_p"]))
        J = J - sol.rigid_inertia
        first_moment = first_moment + sol.first_moment
        par.pairs += sol.pairs
        par.even += sol.even
        par.odd += sol.odd
        par.homotopy.update(sol.homotopy)

    m.add_kinetic_energy(0.5 * ca.dot(w, ca.mtimes(J, w)))
    if P["mass"] is not None:
        add_barycentric_correction(m, platform, mass=P["mass"], first_moment=first_moment)
    # the platform's own inertia (totals minus the parts with their own energies)
    m.add_parameter_condition(J[0, 0], "platform inertia J11 = I1 - Ift - arrays > 0")
    m.add_parameter_condition(J[0, 0] * J[1, 1] - J[0, 1] ** 2, "platform inertia (1-2 block) > 0")
    m.add_parameter_condition(ca.det(J), "platform inertia matrix positive definite")

    m.set_operating_point(x0, {"T_motor": P["cb"] * P["Omega_r"]}, kind="steady",
                          doc="platform at Omega_p, rotor (and fuel) at Omega_r relative to it")
    m.add_structural_rate(P["Omega_p"])
    _analysis_hooks(m, P, fuel_part, bob, par)
    return m


def _parameters(m, arrays, array_data, need_mass):
    """The vehicle's runtime parameters; with arrays, the transverse and axial
    totals include the arrays' rigid inertia."""
    bus = dict(BUS)
    if arrays:
        if array_data == "beam":
            d = frusa_equivalent_beam()
            Ja = pair_inertia(rod_moments(d["L"], d["rhoA"], d["tip_mass"]))
        else:
            Ja = pair_inertia(array_data)
        bus["I1"], bus["I2"], bus["I3"] = bus["I1"] + Ja[0, 0], bus["I2"] + Ja[1, 1], bus["I3"] + Ja[2, 2]
    P = {
        "I1": m.parameter("I1", bus["I1"], "kg*m^2", "total transverse inertia about axis 1 (bob excluded)", ">0"),
        "I2": m.parameter("I2", bus["I2"], "kg*m^2", "total transverse inertia about axis 2 (bob excluded)", ">0"),
        "I3": m.parameter("I3", bus["I3"], "kg*m^2", "axial inertia of the despun section", ">0"),
        "I12": m.parameter("I12", 0.0, "kg*m^2", "platform inertia-matrix product, axes 1-2"),
        "I13": m.parameter("I13", 0.0, "kg*m^2", "platform inertia-matrix product, axes 1-3 (mass balance)"),
        "I23": m.parameter("I23", 0.0, "kg*m^2", "platform inertia-matrix product, axes 2-3 (mass balance)"),
        "Is": m.parameter("Is", bus["Is"], "kg*m^2", "rotor axial inertia, fuel excluded", ">0"),
        "Omega_p": m.parameter("Omega_p", 0.0, "rad/s", "nominal platform rate about axis 3"),
        "Omega_r": m.parameter("Omega_r", 50 * RPM, "rad/s", "nominal rotor spin relative to the platform"),
        "cb": m.parameter("cb", 0.0, "N*m*s/rad", "viscous bearing friction (held by T_motor)", ">=0"),
    }
    P["mass"] = m.parameter("mass", bus["mass"], "kg", "total vehicle mass (barycentric correction)", ">0") \
        if need_mass else None
    return P


def _add_fuel(m, platform, rotor, P, x0, par):
    """Fuel in the rotor's spherical cavity (boundary-layer coefficient from
    hydrazine at the nominal nutation frequency)."""
    If_ = m.parameter("If", 3.92, "kg*m^2", "fuel body axial inertia about the cavity centre", ">0")
    Ift_ = m.parameter("Ift", 3.92, "kg*m^2", "fuel body transverse inertia about the cavity centre", ">0")
    varpi = 2.0
    cf = m.parameter("cf", math.sqrt(HYDRAZINE["rho"] * HYDRAZINE["mu"] * varpi / 2), "kg/(m^2*s)",
                     "fuel boundary-layer coefficient sqrt(rho mu varpi/2)", ">=0")
    Rf = m.parameter("Rf", 0.35, "m", "fuel cavity radius", ">0")
    ch = m.parameter("c_hollow", 0.0, "1", "radius of the cavity's cylindrical hollow / Rf", ">=0")
    m.add_parameter_condition(1 - ch, "fuel cavity hollow ratio c_hollow <= 1")
    Is1, Is3 = cavity_moments(Rf, ch)
    add_fuel(m, platform, "fuel", cavity_rate=rotor.omega, If=If_, Ift=Ift_, cf=cf, Is1=Is1, Is3=Is3)
    x0["fuel_spin_dot"] = P["Omega_r"]
    par.even += ["fuel_spin", "fuel_spin_dot"]
    par.odd += ["fuel_tilt1", "fuel_tilt2", "fuel_tilt1_dot", "fuel_tilt2_dot"]
    par.homotopy["cf"] = ("rigid", None)          # reference filled in by _analysis_hooks
    # an isotropic fuel body's tilt, measured in platform axes, turns at Omega_r with
    # it: a kinematic pair +-i*Omega_r (the fuel's own nutation when If != Ift)
    m.add_structural_rate(P["Omega_r"])
    return {"If": If_, "Ift": Ift_, "Is1": Is1}


def _add_damper(m, platform, par):
    """The pendulum nutation damper pivoted on the spin axis; returns the
    damper and the bob's transverse inertia about the centre of mass."""
    md = m.parameter("md", 2.0, "kg", "damper bob mass", ">0")
    ld = m.parameter("ld", 0.25, "m", "damper rod length", ">0")
    hd = m.parameter("hd", 1.2, "m", "damper pivot station on axis 3 from the vehicle centre of mass")
    kd = m.parameter("kd", 0.86, "N*m/rad", "damper torsional spring, each angle", ">=0")
    cd = m.parameter("cd", 0.045, "N*m*s/rad", "damper viscous coefficient, each angle", ">=0")
    dmp = add_pendulum_damper(m, platform, "damper", mass=md, length=ld, pivot=(0, 0, hd), k=kd, c=cd)
    par.odd += ["damper_delta1", "damper_delta2", "damper_delta1_dot", "damper_delta2_dot"]
    par.homotopy.update({"md": ("scale",), "kd": ("scale",), "cd": ("scale",)})
    return dmp, md * (hd + ld) ** 2


def _analysis_hooks(m, P, fuel_part, bob, par):
    """Inertia ratio and rotor momentum for sweeps, the rigid nutation guess,
    the homotopy of the nutation tracking and the C2 parity."""
    If_ = fuel_part["If"] if fuel_part else 0
    Is_tot = P["Is"] + If_
    I1, I2, Or = P["I1"], P["I2"], P["Omega_r"]
    m.derived_columns = {"R_ratio": Is_tot / ca.sqrt(I1 * I2), "h_rotor": Is_tot * Or}
    wn = gyrostat_nutation(I1 + bob, I2 + bob, P["I3"] + Is_tot, Is_tot * Or, P["Omega_p"])
    if fuel_part:
        par.homotopy["cf"] = ("rigid", fuel_part["Ift"] * ca.fabs(wn) / fuel_part["Is1"])
    m.nutation = NutationSpec(guess=wn, path=par.homotopy)
    m.c2_parity = C2Parity(even=par.even, odd=par.odd, pairs=par.pairs)
