"""Uniform cantilever on a hub spinning at a prescribed constant rate.

The hub spins at ``Omega`` about body axis 3 (prescribed: not a degree of
freedom); the beam lies along body axis 1, clamped at hub radius ``R``.
``EI_flap`` is the bending stiffness toward axis 3 (out of the plane of
rotation), ``EI_chord`` toward axis 2 (in the plane).  The operating point is
the steady spin with the beam undeformed, a relative equilibrium.  Geometric
(centrifugal) stiffening comes from the foreshortening of the beam
(``stiffening=on``); with ``stiffening=off`` the flapwise frequencies do not
change with Omega and the chordwise ones soften as w0^2 - Omega^2: the
classic spin-softening failure of linear modal models.
"""
import casadi as ca

from generator import add_beam, Frame, Model, Option, Section

DESCRIPTION = "cantilever beam on a hub spinning at a prescribed rate (flap and chord bending)"
OPTIONS = {
    "modes": Option(4, "assumed modes per bending direction", minimum=1, maximum=50),
    "stiffening": Option("on", "centrifugal stiffening through foreshortening", choices=("on", "off")),
    "shape": Option("clamped_free", "assumed-mode family", choices=("clamped_free", "polynomial")),
}


def build(modes=4, stiffening="on", shape="clamped_free"):
    m = Model("spinning_beam", DESCRIPTION)
    m.part("hub", "prescribed rotation", "spins at Omega about axis 3")
    L = m.parameter("L", 10.0, "m", "beam length", ">0")
    rhoA = m.parameter("rhoA", 2.0, "kg/m", "mass per unit length", ">0")
    EIf = m.parameter("EI_flap", 400.0, "N*m^2", "bending stiffness toward axis 3 (flapwise)", ">0")
    EIc = m.parameter("EI_chord", 800.0, "N*m^2", "bending stiffness toward axis 2 (chordwise)", ">0")
    R = m.parameter("R", 1.0, "m", "hub radius (beam root station on axis 1)", ">=0")
    Om = m.parameter("Omega", 1.0, "rad/s", "prescribed hub spin rate about axis 3")
    w = ca.vertcat(0, 0, Om)
    add_beam(m, Frame(w, name="hub"), "beam", L=L, section=Section(rhoA, EIc, EIf), root=(R, 0, 0),
             modes=modes, shape=shape, stiffening=(stiffening == "on"))
    m.set_operating_point({}, kind="equilibrium", doc="steady spin, beam undeformed")
    m.stiff = True
    return m
