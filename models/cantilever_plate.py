"""Uniform Kirchhoff plate clamped along its edge xi = 0 on a fixed base.

Product functions: free-free across the width b (rigid translation and
rotation included), clamped-free along the length a.  Frequencies come out
in Leissa's parameter lambda = omega a^2 sqrt(rho h / D).
"""
from generator import add_plate, DomainError, Frame, Model, Option

DESCRIPTION = "cantilever Kirchhoff plate (clamped along one edge) on a fixed base"
OPTIONS = {
    "modes_length": Option(4, "clamped-free functions along the length", minimum=1, maximum=20),
    "modes_width": Option(4, "free-free functions across the width (2 rigid + elastic)", minimum=1,
                          maximum=20),
}
#: Most product functions (modes_length x modes_width): 200 states.
MAX_FUNCTIONS = 100


def build(modes_length=4, modes_width=4):
    if modes_length * modes_width > MAX_FUNCTIONS:
        raise DomainError(f"options modes_length x modes_width of cantilever_plate must be <= {MAX_FUNCTIONS} "
                          f"({2 * MAX_FUNCTIONS} states), got {modes_length} x {modes_width}")
    m = Model("cantilever_plate", DESCRIPTION)
    a = m.parameter("a", 1.0, "m", "length, from the clamped edge (along xi)", ">0")
    b = m.parameter("b", 1.0, "m", "width (along zeta)", ">0")
    h = m.parameter("h", 0.01, "m", "thickness", ">0")
    E = m.parameter("E", 70e9, "Pa", "Young's modulus", ">0")
    nu = m.parameter("nu", 0.3, "1", "Poisson's ratio", "real")
    rho = m.parameter("rho", 2700.0, "kg/m^3", "density", ">0")
    m.add_parameter_condition(0.5 - nu, "Poisson's ratio nu <= 0.5")
    m.add_parameter_condition(nu + 1.0, "Poisson's ratio nu >= -1")
    D = E * h ** 3 / (12 * (1 - nu ** 2))
    add_plate(m, Frame.fixed(), "plate", a=a, b=b, rho_h=rho * h, D=D, nu=nu,
              modes_length=modes_length, modes_width=modes_width)
    m.set_operating_point({}, kind="equilibrium", doc="undeformed, at rest")
    m.stiff = True
    return m
