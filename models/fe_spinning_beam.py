"""The finite-element counterpart of ``spinning_beam``: a uniform cantilever
clamped at hub radius ``R`` on a hub spinning at the prescribed rate
``Omega`` about axis 3, built from ``elements`` Euler-Bernoulli frame
elements (``fe_beam``) and reduced to its lowest ``2 modes`` fixed-interface
modes (``modes`` per bending direction: EI_flap != EI_chord keeps the two
directions' frequencies apart).

Same parameter names and meanings as ``spinning_beam``: ``L``, ``rhoA``,
``EI_flap`` (toward axis 3), ``EI_chord`` (toward axis 2), ``R``, ``Omega``.
The FE-built ones (L, rhoA, EI_flap, EI_chord) are structural: they feed the
eigen-decomposition, so ``--set`` rebuilds the model.  ``R`` and ``Omega``
stay runtime parameters.  Centrifugal stiffening comes from the element
geometric stiffness through the second-order displacement
(``stiffening=on``), as foreshortening does for ``spinning_beam``.  The FE
constants are refined in double-double and rounded to 12 digits, so the
generated C is the same on every machine.
"""
import casadi as ca

from generator import Frame, Model, Option, add_fe_body, fe_beam

DESCRIPTION = "FE cantilever on a hub spinning at a prescribed rate (the FE counterpart of spinning_beam)"
OPTIONS = {
    "elements": Option(20, "Euler-Bernoulli elements along the beam", minimum=1, maximum=1000),
    "modes": Option(4, "fixed-interface modes per bending direction", minimum=1, maximum=50),
    "stiffening": Option("on", "centrifugal stiffening from the geometric stiffness", choices=("on", "off")),
}


def build(elements=20, modes=4, stiffening="on"):
    m = Model("fe_spinning_beam", DESCRIPTION)
    m.part("hub", "prescribed rotation", "spins at Omega about axis 3")
    L = m.structural("L", 10.0, "m", "beam length", ">0")
    rhoA = m.structural("rhoA", 2.0, "kg/m", "mass per unit length", ">0")
    EIf = m.structural("EI_flap", 400.0, "N*m^2", "bending stiffness toward axis 3 (flapwise)", ">0")
    EIc = m.structural("EI_chord", 800.0, "N*m^2", "bending stiffness toward axis 2 (chordwise)", ">0")
    R = m.parameter("R", 1.0, "m", "hub radius (beam root station on axis 1)", ">=0")
    Om = m.parameter("Omega", 1.0, "rad/s", "prescribed hub spin rate about axis 3")
    data = fe_beam(L, elements, rhoA=rhoA, EI_2=EIc, EI_3=EIf, name="beam")
    add_fe_body(m, Frame(ca.vertcat(0, 0, Om), name="hub"), "beam", data=data, modes=2 * modes,
                root=(R, 0, 0), stiffening=(stiffening == "on"), outputs={"tip": elements + 1})
    m.set_operating_point({}, kind="equilibrium", doc="steady spin, beam undeformed")
    m.stiff = True
    return m
