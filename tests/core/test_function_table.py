"""The function table is the C API's: ``Model.functions()`` has the names,
inputs and outputs of the CasADi functions the generated C calls, and the
status codes of the header, the JSON and the Python loader are those of
``generator.core.status``."""
import re

import numpy as np
import pytest

import generator
from generator.codegen import build, emit
from generator.core import status
from generator.core.errors import NonFiniteError

#: (model, build options): unconstrained with parameter conditions and a
#: constrained one (dae_residual, constraints and the z of rhs).
CASES = [("gyrostat", {}), ("samin_flap", {"frame": "mean"})]


def _signature(f):
    return f.name_in(), f.name_out(), [f.sparsity_out(k) for k in range(f.n_out())]


@pytest.mark.parametrize("name,opts", CASES)
def test_python_table_is_the_emitted_table(name, opts):
    """Same names, same inputs and outputs in the same order, same
    Jacobian layout; the emitted Functions are named <v>_casadi_<name>."""
    m = generator.load(name, **opts)
    F = m.functions()
    info = emit.build(m, "v")
    assert list(F) == list(info.funs)
    for key, f in info.funs.items():
        assert f.name() == f"v_casadi_{key}"
        assert _signature(F[key]) == _signature(f), key
    assert F["rhs"].name_out() == ["xdot", "pivots", "pivot_scale"] + (["z"] if m.constraints else [])
    assert F["momentum"].name_out() == ["h_inertial"]
    assert ("dae_residual" in F) == ("constraints" in F) == bool(m.constraints)
    assert {fn.key for fn in info.fns} - {None} <= set(F)


def test_python_table_evaluates_like_the_emitted_one():
    """The emitted table merges common subexpressions; the values are those
    of Model.functions() (1e-14 relative)."""
    m = generator.load("samin_flap", frame="mean")
    F, G = m.functions(), emit.build(m, "v").funs
    x = np.linspace(0.1, 0.5, m.equations().nx)
    p = m.param_vector()
    for a, b in zip(F["rhs"](0.2, x, [], p), G["rhs"](0.2, x, [], p)):
        a, b = np.array(a, float), np.array(b, float)
        assert np.allclose(a, b, rtol=1e-14, atol=1e-14 * np.max(np.abs(b)))


def test_status_codes_have_one_definition():
    """The header's enum, the README table, the c_api section of the JSON
    and the loader's exceptions all come from generator.core.status."""
    m = generator.load("gyrostat")
    info = emit.build(m, "gyro")
    files = emit.render(info, {"operating_point": None})
    enum = re.search(r"enum flexgen_status \{\n(.*?)\n\};", files["gyro.h"], re.S).group(1)
    assert re.findall(r"(FLEXGEN_\w+) = (\d+)", enum) == [(s.name, str(s.value))
                                                          for s in status.STATUSES]
    for s in status.STATUSES:
        assert f"| `{s.name}` | {s.value} |" in files["README.md"]
    assert emit.c_api_metadata(info)["status"] == {s.name: s.value for s in status.STATUSES}
    assert [s.value for s in status.STATUSES] == [status.OK, status.MASS_NOT_PD,
                                                  status.NONFINITE, status.BAD_PARAM,
                                                  status.BAD_ARG]
    with pytest.raises(NonFiniteError, match="f returned FLEXGEN_NONFINITE") as e:
        build._raise(status.NONFINITE, "f")
    assert e.value.status == status.NONFINITE
