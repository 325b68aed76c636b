"""Per-instance axes (issue 14, docs/structured.md): ``add_beam`` and
``add_plate`` accept symbolic axes C_BA, so that one component function can
serve instances that differ only in orientation.  Reference: the same
component built with numeric axes; the symbolic build, with the same numbers
substituted, must give the same T and U at a random state (to 1e-14
relative: identical arithmetic up to the order of a few products)."""
import casadi as ca
import numpy as np
import pytest

import generator
from generator import Frame, Section, add_beam, add_plate
from generator.core.kinematics import axes_matrix


def _rotation(seed):
    Q, _ = np.linalg.qr(np.random.default_rng(seed).standard_normal((3, 3)))
    return Q * np.sign(np.linalg.det(Q))


def _energies(build, axes):
    m = generator.Model("axes_check")
    part = build(m, Frame(w=ca.SX.sym("w", 3)), axes)
    return part.T, part.U, m


def _values(T, U, subs):
    f = ca.Function("e", [ca.vertcat(*subs.keys())], [T, U])
    return [float(v) for v in f(ca.vertcat(*subs.values()))]


BUILDERS = {
    "beam": lambda m, fr, ax: add_beam(m, fr, "b", L=m.parameter("L", 5.0, "m", ""),
                                       section=Section(2.0, 300.0, 200.0), root=(0.3, -0.2, 0.1), axes=ax,
                                       modes=2, outputs=False),
    "plate": lambda m, fr, ax: add_plate(m, fr, "pl", a=2.0, b=1.0, rho_h=3.0, D=50.0, nu=0.3,
                                         root=(0.1, 0.2, 0.0), axes=ax),
}


@pytest.mark.parametrize("kind", sorted(BUILDERS))
def test_symbolic_axes_equal_numeric_axes(kind):
    R = _rotation(4)
    C = ca.SX.sym("C", 3, 3)
    Ts, Us, ms = _energies(BUILDERS[kind], C)
    Tn, Un, mn = _energies(BUILDERS[kind], R)
    rng = np.random.default_rng(2)
    coords = [c.name for c in mn.coords] + [s.name for s in mn.speeds]
    vals = {n: 0.05 * rng.standard_normal() for n in coords}
    w = 0.3 * rng.standard_normal(3)

    def subs(Tx, Ux, mx):
        """Each symbol of T and U at its number: states, w, C (column-major, as SX.sym("C", 3, 3)), parameters."""
        defaults = {p.name: p.default for p in mx.params}
        out = {}
        for s in ca.symvar(ca.vertcat(Tx, Ux)):
            n = s.name()
            if n in vals:
                out[s] = vals[n]
            elif n.startswith("w_"):
                out[s] = w[int(n[2:])]
            elif n.startswith("C_"):
                i = int(n[2:])
                out[s] = R[i % 3, i // 3]
            else:
                out[s] = defaults[n]
        return out
    a = _values(Ts, Us, subs(Ts, Us, ms))
    b = _values(Tn, Un, subs(Tn, Un, mn))
    np.testing.assert_allclose(a, b, rtol=1e-14, atol=1e-14 * max(1.0, max(map(abs, b))))
    assert abs(b[0]) > 1e-6                                 # a moving, deformed part: T is not zero


def test_axes_matrix_kinds():
    assert isinstance(axes_matrix(None), ca.DM) and float(ca.sum1(ca.sum2(axes_matrix(None)))) == 3.0
    assert isinstance(axes_matrix(np.eye(3)), ca.DM)
    assert isinstance(axes_matrix(ca.SX.sym("C", 3, 3)), ca.SX)
    with pytest.raises(generator.ModelDefinitionError, match="3x3"):
        axes_matrix(np.eye(2))
