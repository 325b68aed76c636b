"""CasADi's part of a variant: ``<v>_casadi*.c`` and ``<v>_casadi.h`` from
CasADi's CodeGenerator, post-processed so that the units link under any
``CASADI_CODEGEN_PREFIX``.

CasADi prints its runtime helpers (``casadi_sq``, ``casadi_fabs``,
``casadi_fmax``, ``casadi_sign``, ...) with external linkage and names them
through ``CASADI_PREFIX``: by default ``<unit>__sq``, distinct per unit, but
with a global ``-DCASADI_CODEGEN_PREFIX -DCODEGEN_PREFIX=acados_`` every unit
defines ``acados_sq`` and the link fails.  :func:`make_helpers_static` gives
them internal linkage, so the only external symbols of a unit are the
functions ``<v>_casadi_<name>`` and their ``_n_in`` .. ``_work`` companions
(and CasADi's ``<unit>__casadi_version`` / ``_int_size`` / ``_real_size``),
all carrying the variant prefix.
"""
import os
import re
import tempfile

import casadi as ca

from .build import DERIVATIVE_UNITS, STAGE_UNITS

_PRAGMA_ON = """
/* flexgen: CasADi's calling convention passes (arg, res, iw, w, mem) to every
   function and not all of them use every argument; silence only that warning
   (and that of an unused static runtime helper), only in this file, so that
   users can build with -Wall -Wextra -Werror. */
#if defined(__GNUC__) || defined(__clang__)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wunused-parameter"
#pragma GCC diagnostic ignored "-Wunused-function"
#endif
"""
_PRAGMA_OFF = """#if defined(__GNUC__) || defined(__clang__)
#pragma GCC diagnostic pop
#endif
"""
#: CasADi's scalar temporaries are local variables of each generated SX
#: function (registers and the stack: 25 % faster and 13 % smaller code on
#: modi_deploying) in a unit whose SX functions need at most this many;
#: above it they live in the caller's work (CasADi's ``avoid_stack``).  The
#: catalogue's largest need 1417 (samin_flap_principal's jac, 11 KB).
STACK_TEMPORARIES = 2048
#: ``#define casadi_xxx CASADI_PREFIX(xxx)``: a runtime helper of the unit.
_HELPER = re.compile(r"^#define (casadi_\w+) CASADI_PREFIX\(\w+\)$", re.M)


def after_banner(text):
    """Index just past CasADi's leading comment."""
    k = text.find("*/")
    return text.index("\n", k) + 1 if k >= 0 else 0


def make_helpers_static(c):
    """``c`` with every CasADi runtime helper defined at file scope (a line
    ``<type> casadi_xxx(`` without ``static``) given internal linkage."""
    names = set(_HELPER.findall(c))
    if not names:
        return c
    alt = "|".join(sorted(re.escape(n) for n in names))
    pat = re.compile(r"^(?!static\b)((?:const\s+)?[A-Za-z_][\w ]*?\**\s*)\b(" + alt + r")\(", re.M)
    return pat.sub(lambda m_: "static " + m_.group(1) + m_.group(2) + "(", c)


def temporaries(funs):
    """The most scalar temporaries (doubles) that any SX function among
    ``funs`` or the functions they call needs."""
    return max([0] + [g.sz_w() for f in funs for g in [f] + list(f.find_functions()) if g.is_a("SXFunction")])


def on_stack(funs):
    """Whether the unit of ``funs`` keeps its temporaries on the stack (:data:`STACK_TEMPORARIES`)."""
    return temporaries(funs) <= STACK_TEMPORARIES


def codegen(name, funs, casadi_int="int"):
    """CasADi's CodeGenerator output ``(c, h)`` for ``funs`` under ``name``.

    Options: ``with_header`` (declarations for the public unit),
    ``with_export`` off (no DLL decoration: the public API is the interface),
    ``prefix`` ``name_`` for CasADi's internal helpers, ``avoid_stack``
    (intermediate values in the caller's ``work``) only when the unit's SX
    temporaries exceed :data:`STACK_TEMPORARIES` (:func:`on_stack`), and
    ``casadi_int`` (default ``int``; the units say ``#ifndef casadi_int``, so
    ``-Dcasadi_int="long long int"`` builds them for ``casadi.external``).
    Runtime helpers are made static (:func:`make_helpers_static`).
    """
    cg = ca.CodeGenerator(name, {"with_header": True, "with_export": False, "prefix": name + "_",
                                 "casadi_int": casadi_int, "avoid_stack": not on_stack(funs), "verbose": False})
    for f in funs:
        cg.add(f)
    with tempfile.TemporaryDirectory(prefix="flexgen-cg-") as d:
        cg.generate(d + os.sep)
        with open(os.path.join(d, name + ".c"), encoding="utf-8") as fh:
            c = fh.read()
        with open(os.path.join(d, name + ".h"), encoding="utf-8") as fh:
            h = fh.read()
    c = make_helpers_static(c)
    k = after_banner(c)
    tail = c.rfind("#ifdef __cplusplus")
    return c[:k] + _PRAGMA_ON + c[k:tail] + _PRAGMA_OFF + c[tail:], h


def units(v, funs, stages=None):
    """Unit name -> its functions: ``<v>_casadi`` and ``<v>_casadi_<key>``
    (:data:`DERIVATIVE_UNITS`) for the function table ``funs``.  With the
    two-stage functions ``stages`` (:func:`generator.codegen.emit.casadi_functions`)
    the base unit also holds their ``forward`` pass, which shares its callees
    with the rhs, and a derivative unit its second stage."""
    base, stages = f"{v}_casadi", stages or {}
    out = {base: [funs[k] for k in sorted(funs) if k not in DERIVATIVE_UNITS]
           + ([stages["forward"]] if "forward" in stages else [])}
    for key in DERIVATIVE_UNITS:
        out[f"{base}_{key}"] = [stages.get(key, funs[key])]
    for key in STAGE_UNITS:
        if key in stages:
            out[f"{base}_{key}"] = [stages[key]]
    return out


def stack_doubles(v, funs, stages=None):
    """The most doubles of temporaries a CasADi function of the variant
    keeps on the stack (those of the units that keep them there; 0 if none)."""
    return max([0] + [t for t in (temporaries(fs) for fs in units(v, funs, stages).values())
                      if t <= STACK_TEMPORARIES])


def casadi_sources(info):
    """File name -> text of CasADi's part of the variant: the units
    ``<v>_casadi.c`` and ``<v>_casadi_<key>.c`` (:data:`DERIVATIVE_UNITS`) and
    one header ``<v>_casadi.h`` declaring every function.  Every function is
    named ``<v>_casadi_<what>``."""
    v = info.v
    base = f"{v}_casadi"
    out, decls = {}, []
    for name, funs in units(v, info.funs, info.stages).items():
        c, h = codegen(name, funs)
        out[name + ".c"] = c
        decls.append(h if name == base else h[after_banner(h):])
    guard = f"{info.V}_CASADI_H"
    h = "".join(decls)
    k = after_banner(h)
    out[base + ".h"] = h[:k] + f"#ifndef {guard}\n#define {guard}\n" + h[k:] + \
        f"#endif /* {guard} */\n"
    return out
