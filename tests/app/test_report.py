"""``python -m generator report``: a self-contained HTML report, checked in
headless Chromium (Debian's ``chromium``; .ci/run installs it).

References: Chromium itself renders the page (screenshot, computed styles of
the MathML elements, the visible text); the SX -> SymPy converter is checked
against CasADi's own numeric evaluation of the same expressions; the
symbolic linearized matrices against the engine's numeric linearization.
"""
import functools
import json
import os
import re
import shutil
import subprocess
import sys

import casadi as ca
import numpy as np
import pytest
import sympy as sp

import generator
from generator.app import typeset
from generator.app.sx_to_sympy import to_sympy

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")

PROBE = """
<script>
window.addEventListener("load", () => {
  const maths = Array.from(document.querySelectorAll("math"));
  const rendered = maths.filter(m => getComputedStyle(m).display.includes("math")
                                     && m.getBoundingClientRect().width > 0);
  const img = document.querySelector("img");
  const out = {math: maths.length, rendered: rendered.length,
               img: img ? img.naturalWidth : 0, text: document.body.innerText};
  const pre = document.createElement("pre");
  pre.id = "probe";
  pre.textContent = JSON.stringify(out);
  document.documentElement.appendChild(pre);
});
</script>
"""


@functools.lru_cache(maxsize=None)
def seltzer_report(tmpdir):
    r = subprocess.run([sys.executable, "-m", "generator", "report", "seltzer1973", "-o", tmpdir],
                       cwd=ROOT, capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    with open(os.path.join(tmpdir, "index.html"), encoding="utf-8") as fh:
        return fh.read()


@pytest.fixture(scope="module")
def report_dir(tmp_path_factory):
    d = str(tmp_path_factory.mktemp("report"))
    seltzer_report(d)
    return d


def test_report_content(report_dir):
    """Tables, energies, matrices, eigenvalues and the verdict of the model
    (the verdict and eigenvalue count from Model.linearize, the reference)."""
    text = seltzer_report(report_dir)
    m = generator.load("seltzer1973")
    lin = m.linearize()
    for p in m.params:
        assert f"<code>{p.name}</code>" in text
    for name, _, _ in m.parts:
        assert f"<code>{name}</code>" in text
    for h in ("Kinetic energy", "Potential energy", "Rayleigh dissipation function", "A (state matrix)",
              "B (input matrix)", "Eigenvalues and stability", "Simulated response"):
        assert h in text
    verdict = lin.analysis()["verdict"]
    assert f'class="verdict {verdict}"' in text
    assert len(re.findall(r"<tr><td>\d+</td><td class=\"num\">", text)) == len(lin.states)
    assert text.count("<math") > 20
    assert "A large model: the full nonlinear equations are not typeset" in text   # 18 states
    assert "data:image/png;base64," in text
    assert os.path.getsize(os.path.join(report_dir, "response.png")) > 10000


def test_report_is_self_contained(report_dir):
    text = re.sub(r"data:image/png;base64,[A-Za-z0-9+/=]+", "", seltzer_report(report_dir))
    assert "<script" not in text and "<link" not in text and "@import" not in text
    assert not re.search(r"""(src|href)\s*=\s*["']?(https?:|//)""", text)
    assert "cdn" not in text.lower()


def test_report_renders_in_chromium(report_dir, tmp_path):
    """Chromium lays every MathML element out as math (computed display
    'block math' / 'inline math', non-zero width), the embedded plot loads,
    no raw LaTeX (backslash commands, $, ^{ or _{) is left in the visible
    text, and the screenshot is not blank."""
    if CHROMIUM is None:
        pytest.skip("chromium is not installed and could not be installed (.ci/run runs "
                    "'apt-get install chromium'); the report cannot be checked in a browser here")
    text = seltzer_report(report_dir)
    probe = tmp_path / "probe.html"
    probe.write_text(text.replace("</body>", PROBE + "</body>"), encoding="utf-8")
    flags = ["--headless", "--no-sandbox", "--disable-gpu", "--hide-scrollbars", "--mute-audio",
             "--no-first-run", f"--user-data-dir={tmp_path / 'profile'}"]
    r = subprocess.run([CHROMIUM, *flags, "--virtual-time-budget=5000", "--dump-dom", probe.as_uri()],
                       capture_output=True, text=True, timeout=120)
    found = re.search(r'<pre id="probe">(.*?)</pre>', r.stdout, re.S)
    assert found, r.stderr[-2000:]
    import html
    d = json.loads(html.unescape(found.group(1)))
    assert d["math"] == text.count("<math") and d["math"] > 20
    assert d["rendered"] == d["math"]
    assert d["img"] == 810                     # 9 in x 90 dpi: the plot decoded
    visible = d["text"]
    assert "seltzer1973" in visible and "asymptotically stable" in visible
    for raw in ("\\", "$", "^{", "_{", "\\frac", "\\left"):
        assert raw not in visible, raw
    shot = tmp_path / "report.png"
    page = "file://" + os.path.join(report_dir, "index.html")
    r = subprocess.run([CHROMIUM, *flags, "--window-size=1200,3000", f"--screenshot={shot}", page],
                       capture_output=True, text=True, timeout=120)
    assert shot.exists(), r.stderr[-2000:]
    import matplotlib.image as mpimg
    img = mpimg.imread(str(shot))
    assert img.shape[0] == 3000 and img.shape[1] == 1200
    assert float(np.std(img[..., :3])) > 0.05              # text and plots, not a blank page


# ----- the CasADi SX -> SymPy converter -----------------------------------------------------

def test_converter_matches_casadi_numerically():
    """Every operation kind a model uses (and a few more), as a matrix with a
    structural zero: SymPy's value equals CasADi's to 1e-13 at random points."""
    x = ca.SX.sym("x", 3)
    e = ca.SX(3, 2)
    e[0, 0] = ca.sin(x[0]) * ca.cos(x[1]) ** 2 / (1 + x[2] ** 2) - 0.5 * ca.sqrt(2 + x[0] ** 2)
    e[1, 0] = ca.atan2(x[0], 2 + x[1]) + ca.exp(-x[2]) * ca.tanh(x[0]) + ca.fabs(x[1]) - ca.log(3 + x[2])
    e[2, 1] = x[0] ** 3 + x[1] ** 0.5 * 0 + ca.power(2 + x[2] ** 2, 1.5) + 1 / (4 + x[0]) + ca.tan(0.2 * x[1])
    S = to_sympy(e)
    assert S.shape == (3, 2) and S[0, 1] == 0 and S[1, 1] == 0
    f = ca.Function("f", [x], [e])
    sx = sp.symbols("x_0 x_1 x_2", real=True)
    g = sp.lambdify(sx, S, "numpy")
    rng = np.random.default_rng(3)
    for _ in range(10):
        v = rng.uniform(-1, 1, 3)
        assert np.max(np.abs(np.array(g(*v), float) - np.array(f(v)))) < 1e-13


def test_converter_handles_logical_operations():
    """and / or of comparisons (a deployment profile's ``0 <= t < t_d``
    window, Modi et al. 1983): SymPy's Piecewise gives CasADi's values at
    points on both sides of every edge (exact 0/1 logic, so equality)."""
    t, td = ca.SX.sym("t"), ca.SX.sym("t_d")
    e = ca.vertcat(ca.if_else(ca.logic_and(t >= 0, t < td), t / td, 1.0),
                   ca.if_else(ca.logic_or(t < 0, t >= td), 2.0, -1.0))
    S = to_sympy(e, {"t": sp.Symbol("t", real=True), "t_d": sp.Symbol("t_d", real=True)})
    f = ca.Function("f", [t, td], [e])
    for tv in (-1.0, 0.0, 0.5, 2.0, 3.0):
        got = np.array(S.subs({sp.Symbol("t", real=True): tv, sp.Symbol("t_d", real=True): 2.0}), float).ravel()
        assert np.array_equal(got, np.array(f(tv, 2.0)).ravel()), tv


def test_converter_keeps_exact_constants():
    x = ca.SX.sym("x")
    S = to_sympy(0.5 * x ** 2 + 0.25 * x + 3)[0, 0]
    X = sp.Symbol("x", real=True)
    assert sp.simplify(S - (X ** 2 / 2 + X / 4 + 3)) == 0


@pytest.mark.parametrize("model", ["double_pendulum", "seltzer1973"])
def test_energies_convert_exactly(model):
    """T, V and R of a catalogue model through SymPy equal CasADi's values at
    random states (1e-12 relative): what the report typesets is what the
    engine differentiates."""
    m = generator.load(model)
    pv = m.param_vector()
    rng = np.random.default_rng(7)
    x = 0.1 * rng.standard_normal(len(m.state_names))
    vals = dict(zip(m.state_names, x))
    vals.update(zip(m.param_names, pv))
    vals["t"] = 0.3
    for e in (m.T, m.V, m.R):
        f = ca.Function("e", [m.t, m.x, m.p], [e])
        ref = float(f(0.3, x, pv))
        S = to_sympy(e)[0, 0]
        got = float(S.subs({s: vals[s.name] for s in S.free_symbols}))
        assert got == pytest.approx(ref, rel=1e-12, abs=1e-12 * (1 + abs(ref)))


def test_symbolic_linearization_equals_numeric():
    """The report's symbolic A, K of double_pendulum (SymPy, in the
    parameters) evaluated at the defaults equal Model.linearize's numbers."""
    from generator.app.report import _linearization_expr
    m = generator.load("double_pendulum")
    lin = m.linearize()
    pv = dict(zip(m.param_names, m.param_vector()))
    for key in ("A", "K", "C", "M"):
        S = to_sympy(_linearization_expr(m, key))
        got = np.array(S.subs({s: pv[s.name] for s in S.free_symbols}), float)
        np.testing.assert_allclose(got, getattr(lin, key), rtol=1e-12, atol=1e-12)


def test_small_models_get_the_nonlinear_equations():
    """double_pendulum (4 states): M(q) and f are typeset; M's LaTeX holds the
    closed form l1^2 (m1 + m2) and the coupling cos(theta1 - theta2)."""
    from generator.app import report
    m = generator.load("double_pendulum")
    blocks = report.nonlinear(m, typeset.model_symbol_names(m))
    assert [b["title"] for b in blocks] == ["Mass matrix", "Forcing (M v' = f)"]
    tex = blocks[0]["latex"][0]
    assert r"l_{1}^{2} \left(m_{1} + m_{2}\right)" in tex
    assert r"\cos{\left(\theta_{\mathrm{link1}} - \theta_{\mathrm{link2}} \right)}" in tex
    assert all(b["math"][0].startswith("<math") for b in blocks)


@pytest.mark.parametrize("name,coordinate,tex", [
    ("core_w1", True, r"\omega_{\mathrm{core},1}"),
    ("core_th2_dot", True, r"\dot{\theta}_{\mathrm{core},2}"),
    ("tip1_u3_dot", True, r"\dot{u}_{\mathrm{tip1},3}"),
    ("Gamma2", False, r"\Gamma_{2}"),
    ("alpha12", False, r"\alpha_{12}"),
    ("EI_flap", False, r"EI_{\mathrm{flap}}"),
    ("rhoA", False, r"\rho A"),
    ("Omega", False, r"\Omega"),
])
def test_latex_names(name, coordinate, tex):
    assert typeset.latex_name(name, coordinate) == tex


def test_mathml_has_no_latex_left():
    """latex2mathml turns the report's constructs into MathML elements."""
    out = typeset.mathml(r"T = \frac{1}{2} \left[\begin{matrix}1 & \dot{\theta}_{\mathrm{a},1}"
                         r"\\ \sqrt{x} & \sin{\left(x \right)}\end{matrix}\right]")
    assert out.startswith("<math") and "<mfrac>" in out and "<mtable>" in out and "<msqrt>" in out
    assert "\\" not in re.sub(r"<[^>]+>", "", out)
