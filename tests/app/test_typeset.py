"""The report's number display (issue 16): near-rational coefficients as
rationals, quadrature noise dropped, other coefficients at six digits."""
import sympy as sp

from generator.app import typeset


def test_near_rationals_become_rationals():
    """0.49999999999999994 (= 1/2 - 2^-54) and 1/3 + 1e-16 are within 1e-12 of
    rationals with denominators <= 1000; 0.1234567 is not (its nearest such
    rational, 10/81, is 2e-5 away)."""
    x = sp.Symbol("x")
    e = typeset.tidy(0.49999999999999994 * x + (1 / 3 + 1e-16) * x ** 2 + 0.1234567 * x ** 3)
    assert e.coeff(x, 1) == sp.Rational(1, 2)
    assert e.coeff(x, 2) == sp.Rational(1, 3)
    c3 = e.coeff(x, 3)
    assert isinstance(c3, sp.Float) and abs(float(c3) - 0.1234567) < 1e-6


def test_noise_terms_are_dropped_in_every_sum():
    """8.3e-17 beside a term of order 1 is below 1e-12 of it and goes; 1e-9
    stays (a real coefficient of a small term); nested sums too."""
    x, y = sp.symbols("x y")
    e = typeset.tidy(2.5 * x + 8.3e-17 * y + 1e-9 * x * y + sp.cos(x + 6.4e-18 * y))
    assert e.free_symbols == {x, y}
    assert sp.Float(8.3e-17) not in e.atoms(sp.Float)
    assert e.has(sp.cos(x)) and not e.has(6.4e-18 * y)
    assert any(abs(float(f) - 1e-9) < 1e-15 for f in e.atoms(sp.Float))


def test_all_noise_leaves_zero():
    assert typeset.tidy(sp.Integer(0)) == 0


def test_a_product_of_sums_is_not_distributed():
    """A long term m (a1 v1 + ... + a4 v4)(b1 v1 + ... + b4 v4) stays one term
    (distributing it would print 16); m (v1^2 + v2^2 + v3^2) with one sum
    among its factors is distributed into three (the 160-character rule)."""
    v = sp.symbols("velocity_component_1:5", real=True)
    a = sum((k + 1) * 0.00316261 * x for k, x in enumerate(v))
    b = sum((k + 2) * 0.00427672 * x for k, x in enumerate(v))
    terms = typeset._split_terms(1300 * a * b, 40, {})
    assert len(terms) == 1
    assert len(typeset._split_terms(sp.Symbol("mass") * sum(x ** 2 for x in v[:3]), 40, {})) == 3


def test_floats_made_after_tidy_print_as_numbers_without_point_zero():
    """Factoring 0.739101 out of 0.739101 L + 0.739101 R leaves the Float 1.0
    beside L; the printed LaTeX shows L, never "1.0 L" (nor 2.0 for 2)."""
    L, R = sp.symbols("L R", positive=True)
    e = sp.Float(0.739101) * (sp.Float(1.0) * L + sp.Float(2.0) * R)
    tex = typeset.latex(sp.Mul(e, 1, evaluate=False), {})
    assert "1.0" not in tex and "2.0" not in tex and "0.739101" in tex
