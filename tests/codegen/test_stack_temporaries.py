"""CasADi's scalar temporaries: local variables of the generated functions
when a unit's SX functions need at most casadi_units.STACK_TEMPORARIES
doubles, the caller's work above it; the header's <V>_STACK_DOUBLES and the
json's stack_temporaries_doubles give the bound."""
import json
import os
import re

import casadi as ca

import generator
from generator.app import export
from generator.codegen import casadi_units

#: a local declaration line of CasADi's code: ``casadi_real a00, a01, ...;``
_LOCALS = re.compile(r"^\s*casadi_real (a\d+(?:, a\d+)*);$", re.M)


def _function():
    x = ca.SX.sym("x", 4)
    y = ca.sin(x[0]) * x[1] + ca.cos(x[2]) * x[3] ** 2
    return ca.Function("tmp_f", [x], [ca.vertcat(y, y * x[0] - x[3], ca.exp(x[1]) * y)])


def _locals_per_function(c):
    """The number of local temporaries each generated function declares."""
    out = []
    for body in re.split(r"\n(?=static int casadi_f\d+\()", c)[1:]:
        body = body[:body.find("\n}\n")]
        out.append(sum(len(m.group(1).split(", ")) for m in _LOCALS.finditer(body)))
    return out


def test_small_unit_keeps_temporaries_in_locals(monkeypatch):
    f = _function()
    c, _ = casadi_units.codegen("u_small", [f])
    assert casadi_units.on_stack([f])
    assert max(_locals_per_function(c)) == f.sz_w() > 0
    # above the bound the same function keeps them in the caller's work
    monkeypatch.setattr(casadi_units, "STACK_TEMPORARIES", f.sz_w() - 1)
    assert not casadi_units.on_stack([f])
    c, _ = casadi_units.codegen("u_small", [f])
    assert max(_locals_per_function(c)) == 0
    assert re.search(r"w\[\d+\]=", c)


def test_header_and_json_give_the_stack_bound(tmp_path):
    """rigid_body: every unit on the stack; the declared bound is the largest
    number of locals any generated function declares (read from the C)."""
    m = generator.load("rigid_body")
    export.write_variant(m, str(tmp_path), "rb")
    declared = []
    for name in sorted(os.listdir(tmp_path)):
        if name.startswith("rb_casadi") and name.endswith(".c"):
            with open(tmp_path / name) as fh:
                declared += _locals_per_function(fh.read())
    with open(tmp_path / "rb.h") as fh:
        bound = int(re.search(r"#define RB_STACK_DOUBLES (\d+)", fh.read()).group(1))
    with open(tmp_path / "rb.json") as fh:
        meta = json.load(fh)
    assert bound == max(declared) > 0
    assert meta["c_api"]["stack_temporaries_doubles"] == bound
