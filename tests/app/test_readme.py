"""The README's "Write your own model" example works as printed."""
import pathlib
import re
import types

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[2]


def test_readme_model_example():
    """The example cross has I1 = 2m(b^2+c^2), I2 = 2m(a^2+c^2), I3 = 2m(a^2+b^2)
    and spins about its major axis: nutation +-i Omega sqrt((I3-I1)(I3-I2)/(I1 I2))
    (rigid-body closed form), 1e-10 relative."""
    text = (ROOT / "README.md").read_text()
    code = re.search(r"```python\n(# models/spinning_cross.py\n.*?)```", text, re.S).group(1)
    mod = types.ModuleType("spinning_cross")
    exec(compile(code, "README.md", "exec"), mod.__dict__)
    m = mod.build()
    lin = m.linearize()
    ev = lin.eigenvalues
    Om, mass, a, b, c = 0.5, 10.0, 2.0, 1.0, 0.5
    I1, I2, I3 = 2 * mass * (b * b + c * c), 2 * mass * (a * a + c * c), 2 * mass * (a * a + b * b)
    w = Om * np.sqrt((I3 - I1) * (I3 - I2) / (I1 * I2))
    assert np.min(np.abs(ev - 1j * w)) < 1e-10 * w
    assert np.min(np.abs(ev - 1j * Om)) < 1e-10          # the kinematic pair
    assert lin.analysis()["verdict"] == "marginal"


def test_readme_component_example():
    """The README's hub with two opposite cantilevers (components on the
    hub's frame).  Bending combinations with no net angular momentum about
    the hub (in-plane v1 = -v2, out-of-plane w1 = w2) leave the hub at rest,
    so they vibrate at the clamped-free closed form
    w_k = (beta_k L)^2 sqrt(EI/(rhoA L^4)), beta_1 L = 1.8751040687,
    beta_2 L = 4.6940911330 (Blevins table 8-1).  The clamped-free basis
    contains these eigenfunctions exactly, so the Ritz values are exact up to
    quadrature and eigen-solver rounding: 1e-9 relative."""
    text = (ROOT / "README.md").read_text()
    code = re.search(r"```python\n(# models/hub_two_beams.py\n.*?)```", text, re.S).group(1)
    mod = types.ModuleType("hub_two_beams")
    exec(compile(code, "README.md", "exec"), mod.__dict__)
    m = mod.build()
    assert [n for n in m.state_names if n.startswith("beam2_")][:4] == \
        ["beam2_y1", "beam2_y2", "beam2_z1", "beam2_z2"]
    f = np.array([md["frequency_rad_s"] for md in m.linearize().analysis()["modes"]])
    EI, rhoA, L = 900.0, 1.5, 8.0
    for bl in (1.8751040687, 4.6940911330):
        w = bl ** 2 * np.sqrt(EI / (rhoA * L ** 4))
        assert np.sum(np.abs(f - w) < 1e-9 * w) == 2     # the v and the w combination
    # the combinations that turn the hub are stiffer than the clamped beam
    assert np.sum(f > 1.8751040687 ** 2 * np.sqrt(EI / (rhoA * L ** 4)) * (1 + 1e-6)) >= 6
