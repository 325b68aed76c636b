"""Issue 16 item 6: the report's mode shapes, rational coefficients and
compact matrices.

References: the closed-form matrices of a two-mass spring chain
(M = diag(m1, m2), K = [[k1 + k2, -k2], [-k2, k2]]) through numpy's eig,
independent of the engine (frequencies and eigenvector ratios to 1e-9);
for the matrices, the engine's numeric linearization (the report's 6-digit
numbers) and the structure of a cantilever's equations (bending toward a2
and a3 uncoupled: structural zeros).
"""
import html
import re

import numpy as np
import pytest

import generator
from generator import Model
from generator.analysis.mode_shapes import mode_shapes
from generator.app import matrix_view, report, typeset

M1, M2, K1, K2, K3 = 1.0, 2.0, 3.0, 5.0, 0.7


def chain():
    """Two masses on springs: ground -k1- mass1 -k2- mass2, and a quartic
    spring k3 x2^4 / 3 (zero stiffness at rest); the coefficients are
    written with rounding noise: (0.1 + 0.2) / 0.6 = 0.5000000000000001 and
    1 / 3."""
    m = Model("chain", "two masses on springs")
    m1 = m.parameter("m1", M1, "kg", "first mass", ">0")
    m2 = m.parameter("m2", M2, "kg", "second mass", ">0")
    k1 = m.parameter("k1", K1, "N/m", "ground spring", ">0")
    k2 = m.parameter("k2", K2, "N/m", "coupling spring", ">0")
    k3 = m.parameter("k3", K3, "N/m^3", "quartic spring", ">=0")
    x1, v1 = m.coordinate("mass1", "x", "m", "first position")
    x2, v2 = m.coordinate("mass2", "x", "m", "second position")
    half = (0.1 + 0.2) / 0.6
    m.add_kinetic_energy(half * m1 * v1 ** 2 + half * m2 * v2 ** 2)
    m.add_potential_energy(0.5 * k1 * x1 ** 2 + 0.5 * k2 * (x2 - x1) ** 2 + (1.0 / 3.0) * k3 * x2 ** 4)
    m.set_operating_point({}, kind="equilibrium")
    return m


def closed_form_modes():
    """[(omega, x2/x1)] of the chain from numpy's eig of A = [[0, I], [-M^-1 K, 0]]."""
    M = np.diag([M1, M2])
    K = np.array([[K1 + K2, -K2], [-K2, K2]])
    A = np.block([[np.zeros((2, 2)), np.eye(2)], [-np.linalg.solve(M, K), np.zeros((2, 2))]])
    ev, V = np.linalg.eig(A)
    out = [(z.imag, V[1, k] / V[0, k], V[:, k] / V[np.argmax(np.abs(V[:, k])), k])
           for k, z in enumerate(ev) if z.imag > 0]
    return sorted(out, key=lambda r: r[0])


@pytest.fixture(scope="module")
def chain_report(tmp_path_factory):
    d = tmp_path_factory.mktemp("chain")
    path = report.build(chain(), str(d))
    with open(path, encoding="utf-8") as fh:
        return fh.read()


def _section(text, title):
    a = text.index(f"<h2>{title}</h2>")
    b = text.find("<h2>", a + 5)
    return text[a:b if b > 0 else None]


def test_mode_shapes_match_the_closed_form():
    """Frequencies and named eigenvector ratios x2/x1 equal numpy's eig of the
    closed-form matrices (1e-9); the largest component is exactly 1."""
    lin = chain().linearize()
    shapes = mode_shapes(lin)
    ref = closed_form_modes()
    assert len(shapes) == len(ref) == 2
    for s, (w, ratio, vec) in zip(shapes, ref):
        assert s.frequency_rad_s == pytest.approx(w, rel=1e-9)
        c = dict(s.dominant())
        assert c["mass2_x"] / c["mass1_x"] == pytest.approx(ratio, rel=1e-9)
        assert max(abs(v) for v in s.vector) == pytest.approx(1.0, abs=1e-15)
        assert 1.0 in [complex(v) for v in s.vector]
        np.testing.assert_allclose(np.array([c[n] for n in s.states]), vec, rtol=1e-9, atol=1e-12)
        assert abs(s.damping_ratio) < 1e-12


def test_report_mode_shape_section(chain_report):
    """The section lists each mode's frequency and its components at 6 digits,
    as the closed form gives them."""
    sec = html.unescape(_section(chain_report, "Mode shapes"))
    for k, (w, _, vec) in enumerate(closed_form_modes(), start=1):
        assert f"Mode {k}: \u03c9 = {w:.6g} rad/s" in sec
        for name, c in zip(["mass1_x", "mass2_x", "mass1_x_dot", "mass2_x_dot"], vec):
            assert f"<code>{name}</code></th><td class=\"num\">{report._g(0.0 if abs(c.real) < 1e-12 else c.real)}" \
                in sec, (name, c)


def test_kinematic_eigenvalues_have_no_mode_shape():
    """gyrostat: 8 eigenvalues, of which 6 structural (cyclic angles,
    the +-i Omega_p pair of the inertial angles): one mode shape, the
    nutation, whose frequency is the eigen-analysis's mode."""
    lin = generator.load("gyrostat").linearize()
    shapes = mode_shapes(lin)
    modes = lin.analysis()["modes"]
    assert len(lin.eigenvalues) == 8 and len(shapes) == len(modes) == 1
    assert shapes[0].frequency_rad_s == pytest.approx(modes[0]["frequency_rad_s"], rel=1e-12)
    names = [n for n, _ in shapes[0].dominant()]
    assert "rotor_angle" not in names and {"platform_w1", "platform_w2"} <= set(names)


def test_coefficients_are_shown_as_rationals(chain_report):
    """0.5000000000000001 (m1 v1^2 + m2 v2^2) and (1/3) k3 x2^4 are typeset
    with the rationals 1/2 and 1/3 (k3 x2^4 / 3)."""
    m = chain()
    blocks = {b["title"]: b for b in report.energies(m, typeset.model_symbol_names(m))}
    T = " ".join(blocks["Kinetic energy"]["latex"])
    V = " ".join(blocks["Potential energy"]["latex"])
    assert T.startswith(r"T = \frac{1}{2} \left(m_{1}") and "0.5" not in T and "5000" not in T
    assert r"\frac{k_{3} x_{\mathrm{mass2}}^{4}}{3}" in V and "0.333" not in V and "3333" not in V
    sec = _section(chain_report, "Energies")
    assert "<mfrac>" in sec and "0.333" not in sec and "0.5000" not in sec


def test_matrices_are_compact(chain_report):
    """The chain's M is symmetric and diagonal: m1 and m2 on the diagonal,
    the structural zero marked, the lower triangle not repeated; K_s has
    k1 + k2, -k2, k2 once; G and K_c (zero) are absent."""
    sec = _section(chain_report, "Linearization")
    assert "M (mass)" in sec and "K_s (stiffness" in sec
    assert "G (gyroscopic" not in sec and "K_c (circulatory" not in sec
    m_tab = sec[sec.index("M (mass)"):sec.index("K_s (stiffness")]
    cells = re.findall(r'<td class="num">(.*?)</td>', m_tab, re.S)
    assert len(cells) == 4 and cells[2] == ""                   # (1,1), (1,2), (2,1) blank, (2,2)
    assert cells[1] == "\u00b7" and "m_{1}" not in cells[0] and "<mi>m</mi>" in cells[0]
    k_tab = sec[sec.index("K_s (stiffness"):]
    k_cells = re.findall(r'<td class="num">(.*?)</td>', k_tab, re.S)[:4]
    assert k_cells[2] == "" and k_cells[1] == typeset.mathml("- k_{2}", False)
    assert k_cells[3] == typeset.mathml("k_{2}", False) and "<mi>k</mi>" in k_cells[0]


@pytest.fixture(scope="module")
def beam_report(tmp_path_factory):
    d = tmp_path_factory.mktemp("beam")
    m = generator.load("spinning_beam")
    path = report.build(m, str(d))
    with open(path, encoding="utf-8") as fh:
        return m, html.unescape(fh.read())


def test_large_matrix_is_shown_by_nonzero_blocks(beam_report):
    """spinning_beam (16 states): A is a block map, two identity blocks named
    and only the two stiffness blocks drawn (bending toward a2 and a3 are
    uncoupled), with the engine's numbers at 6 digits; the symmetric M and K_s
    show the upper triangle only: M is L rhoA on the diagonal (the 1e-17
    quadrature noise of the orthonormal modes dropped), K_s has 16 zeros
    between the two bending directions, and its wide entries are abbreviated."""
    m, text = beam_report
    lin = m.linearize()
    sec = _section(text, "Linearization")
    a_part = sec[sec.index("A (state matrix)"):sec.index("M (mass)")]
    assert "block map of A" in a_part
    assert "A[beam_y \u00d7 beam_y_dot] = I (identity)" in a_part
    assert "A[beam_z \u00d7 beam_z_dot] = I (identity)" in a_part
    assert sorted(re.findall(r"<caption>(A\[.*?\])</caption>", a_part)) == \
        ["A[beam_y_dot \u00d7 beam_y]", "A[beam_z_dot \u00d7 beam_z]"]
    s = lin.states
    for i, j in ((s.index("beam_y1_dot"), s.index("beam_y1")), (s.index("beam_z3_dot"), s.index("beam_z2"))):
        assert f">{lin.A[i, j]:.6g}<" in a_part
    m_part = sec[sec.index("M (mass)"):sec.index("K_s (stiffness")]
    cells = re.findall(r'<td class="num">(.*?)</td>', m_part, re.S)
    assert len(cells) == 64                  # orthonormal modes: M = L rhoA I, the 1e-17 noise dropped
    assert sum(c == "" for c in cells) == 28 and sum(c == "\u00b7" for c in cells) == 28
    k_part = sec[sec.index("K_s (stiffness"):sec.index("<h2>", sec.index("K_s (stiffness")) if "<h2>" in sec[
        sec.index("K_s (stiffness"):] else None]
    cells = re.findall(r'<td class="num">(.*?)</td>', k_part, re.S)
    assert len(cells) == 64
    assert sum(c == "" for c in cells) == 28 and sum(c == "\u00b7" for c in cells) == 16   # y-z uncoupled
    assert "where" in sec and "c_{1}" not in sec and "<msub><mi>c</mi><mrow><mn>1</mn></mrow></msub>" in sec


def test_view_groups_symmetric_blocks_once():
    """A 12 x 12 symmetric matrix of three families (hub_th, beam_y, beam_z)
    with beam_y and beam_z uncoupled: the block map has the upper blocks only,
    the drawn blocks are the five upper non-zero ones."""
    names = [f"hub_th{k}" for k in (1, 2, 3)] + [f"beam_y{k}" for k in range(1, 5)] + \
        [f"beam_z{k}" for k in range(1, 6)]
    rng = np.random.default_rng(2)
    S = rng.standard_normal((12, 12))
    S = S + S.T
    S[3:7, 7:] = S[7:, 3:7] = 0.0
    v = matrix_view.view("S", "S", S, names, names, [""] * 12, [""] * 12, "symmetric")
    assert [b["where"] for b in v["blocks"]] == ["hub_th \u00d7 hub_th", "hub_th \u00d7 beam_y",
                                                 "hub_th \u00d7 beam_z", "beam_y \u00d7 beam_y",
                                                 "beam_z \u00d7 beam_z"]
    assert v["coupling"]["rows"][1][1] == ["\u25a1", "\u25a0", ""]
    diag = v["blocks"][0]["rows"]
    assert diag[1][1][0] == "" and diag[0][1][1] == f"{S[0, 1]:.6g}"


def test_response_length_rule():
    """Six periods of the slowest mode, or three time constants of the slowest
    decay when longer; 10 s with neither; clipped to [1, 2000] s."""
    import math
    from generator.app.report import response_length
    mode = lambda w: {"frequency_rad_s": w}          # noqa: E731
    assert response_length({"modes": [mode(2.0), mode(5.0)], "decay_rates": []}) == 6 * 2 * math.pi / 2.0
    assert response_length({"modes": [mode(2.0)], "decay_rates": [0.05, 1.0]}) == 3 / 0.05
    assert response_length({"modes": [mode(2.0)], "decay_rates": [10.0]}) == 6 * 2 * math.pi / 2.0
    assert response_length({"modes": [], "decay_rates": []}) == 10.0
    assert response_length({"modes": [mode(100.0)]}) == 1.0
    assert response_length({"modes": [mode(1e-4)], "decay_rates": []}) == 2000.0
