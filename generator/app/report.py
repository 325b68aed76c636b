"""``python -m generator report MODEL [--option ...] [--set ...] -o DIR``:
a self-contained HTML report of one model.

``DIR/index.html`` holds, with no external resource (no CDN, no script):

* the parts, states, inputs and parameters tables;
* the energies T, V and the Rayleigh function R, converted from the CasADi
  expressions the engine differentiates (:mod:`generator.app.sx_to_sympy`),
  kept readable (:func:`generator.app.typeset.readable`) and typeset as MathML;
* for small models, the nonlinear equations ``M(q) v' = f``; for all, the
  linearized matrices at the operating point (A, B; M, D, G, K_s, K_c, F of
  the second-order form) as compact block views
  (:mod:`generator.app.matrix_view`), symbolic in the parameters when that
  stays small, else numeric;
* the eigenvalues with frequencies and damping ratios, and the verdict;
* the mode shapes: each vibration mode's eigenvector by state, largest
  component 1, its dominant components (:mod:`generator.analysis.mode_shapes`);
* a simulated response from the operating point with a small kick to every
  speed (matplotlib PNG, embedded as base64 and written beside as
  ``response.png``), computed in a forked child on the second core while
  the typesetting runs (:mod:`generator.app.background`).
"""
import base64
import html
import io
import math
import os

import casadi as ca
import numpy as np

from ..core.version import __version__
from . import matrix_view, progress, typeset
from .background import Background
from ..core import budget
from ..core.declarations import finite_number
from ..core.errors import FlexgenError
from ..core.fileio import write_bytes, write_text
from .sx_to_sympy import to_sympy
from ..analysis.mode_shapes import DOMINANT, mode_shapes

#: Models with at most this many states get the full nonlinear equations.
SMALL_NX = 8
#: Largest straight-line program (CasADi instructions) converted to SymPy
#: for a symbolic matrix; larger ones are shown numerically.
MAX_INSTRUCTIONS = 1500
#: Largest SymPy tree (typeset.tree_size: what printing traverses) of an
#: expression typeset symbolically; an SX DAG with much sharing (a linear
#: solve, a Kepler iteration) converts to an exponentially larger tree, and
#: is shown numerically (matrices) or described (energies) instead.
MAX_TREE = 4000
#: Largest total SymPy tree of a matrix typeset symbolically (else numeric):
#: entry by entry simplification costs about 1 ms per node.
MAX_MATRIX_TREE = 3000
#: Dominant components listed per mode shape (the largest ones).
MAX_COMPONENTS = 12
#: Sample points of the simulated response.
SAMPLES = 400
#: Wall-clock budget of the simulated response (s): past it the report is
#: written with a note where the plot would be.
RESPONSE_BUDGET = 60.0
#: Tolerances of the simulated response: a plot (and an energy drift below
#: 1e-8) needs no more; half the cost of the default 1e-11 on the 34-state dual_spin.
RESPONSE_RTOL, RESPONSE_ATOL = 1e-9, 1e-11


def _instructions(expr, syms):
    return ca.Function("n", [ca.vertcat(*syms)] if syms else [ca.SX(0, 1)], [ca.SX(expr)]).n_instructions()


def _symbolic_block(title, lhs, expr, model, names, prefer=()):
    """A matrix or scalar typeset symbolically, or None when too large."""
    expr = ca.SX(expr)
    syms = ca.symvar(expr)
    if _instructions(expr, syms) > MAX_INSTRUCTIONS:
        return None
    S = to_sympy(expr)
    if any(typeset.tree_size(e, MAX_TREE) > MAX_TREE for e in S):
        return None
    S = S.applyfunc(lambda e: typeset.readable(e, prefer, rational=True))
    if S.shape == (1, 1):
        lines = typeset.latex_lines(lhs, S[0, 0], names)
    else:
        lines = [f"{lhs} = " + typeset.latex(S, names)]
    return {"title": title, "math": [typeset.mathml(t) for t in lines], "latex": lines}


def energies(model, names):
    """The energy blocks: T, V, R (always typeset)."""
    import sympy as sp
    speeds = [sp.Symbol(s.name, real=True) for s in model.speeds]
    out = []
    for title, lhs, e in (("Kinetic energy", "T", model.T), ("Potential energy", "V", model.V),
                          ("Rayleigh dissipation function", "R", model.R)):
        S = to_sympy(e)[0, 0]
        size = typeset.tree_size(S, MAX_TREE)
        if size > MAX_TREE:
            out.append({"title": title, "math": [], "latex": [],
                        "note": f"{lhs} is not typeset: as a formula it has more than {MAX_TREE:,} nodes "
                                "(shared subexpressions such as an orbit's Kepler solution, repeated); "
                                "the linearized matrices below give its second derivatives."})
            continue
        S = typeset.readable(S, speeds if lhs != "V" else ())
        lines = typeset.latex_lines(lhs, S, names)
        out.append({"title": title, "math": [typeset.mathml(t) for t in lines], "latex": lines})
    return out


def nonlinear(model, names):
    """M(q) and f(t, q, v, u) of ``M v' = f`` for small models, else []."""
    eq = model.equations()
    if eq.nx > SMALL_NX:
        return []
    out = []
    for title, lhs, e in (("Mass matrix", "M", eq.M), ("Forcing (M v' = f)", "f", eq.f)):
        b = _symbolic_block(title, lhs, e, model, names)
        if b is None:
            return []
        out.append(b)
    return out


def linearized(model, lin, names, params):
    """Linearized matrices at the operating point as compact block views
    (:mod:`generator.app.matrix_view`): A and B, and for the second-order
    form M, D and G (the symmetric and skew parts of C), K_s and K_c (of K)
    and F.  Symbolic in p when the model is small, the matrix independent of
    t and its formula not too large (:data:`MAX_MATRIX_TREE`), else numeric
    at the parameter values used."""
    eq = model.equations()
    nq, states, inputs = eq.q.numel(), list(lin.states), list(lin.inputs)
    kinds = ["coordinates"] * nq + ["speeds"] * (len(states) - nq)
    coords = states[:nq]
    sx = _SymbolicMatrices(model, names) if eq.nx <= 2 * SMALL_NX else None
    items = [("A", "A (state matrix)", lin.A, states, states, kinds, kinds, None),
             ("B", "B (input matrix)", lin.B, states, inputs, kinds, ["inputs"] * len(inputs), None)]
    if lin.M is not None:
        D, G, Ks, Kc = lin.damping_split()
        cq = [""] * nq
        items += [("M", "M (mass)", lin.M, coords, coords, cq, cq, "symmetric"),
                  ("D", "D (damping: the symmetric part of C)", D, coords, coords, cq, cq, "symmetric"),
                  ("G", "G (gyroscopic: the skew-symmetric part of C)", G, coords, coords, cq, cq, "skew"),
                  ("K_s", "K_s (stiffness: the symmetric part of K)", Ks, coords, coords, cq, cq, "symmetric"),
                  ("K_c", "K_c (circulatory: the skew-symmetric part of K)", Kc, coords, coords, cq, cq, "skew"),
                  ("F", "F (input)", lin.F, coords, inputs, cq, ["inputs"] * len(inputs), None)]
    out = []
    for key, title, val, rows, cols, rk, ck, sym in items:
        if val is None or not np.size(val):
            continue
        # with a second-order form, A = [0 I; -M^-1 K, -M^-1 C] is numeric (its entries are M^-1 products)
        second = lin.M is not None and key in ("A", "B")
        S, structure = sx.get(key, numeric=second) if sx is not None else (None, None)
        what = ("symbolic in the parameters, at the operating point" if S is not None
                else "numeric, at the parameter values used")
        v = matrix_view.view(f"{title} ({what})", key, val, rows, cols, rk, ck, sym, S, names, structure)
        if not v["blocks"] and key in ("D", "G", "K_c"):
            continue                              # an absent damping, gyroscopic or circulatory part
        out.append(v)
    return out


class _SymbolicMatrices:
    """The linearization's matrices as SymPy (readable entries), with their
    structural non-zeros; None for a matrix that depends on t or whose
    formula is larger than MAX_MATRIX_TREE."""

    def __init__(self, model, names):
        self.model, self.names, self.memo = model, names, {}

    def _sx(self, key):
        base = {"D": "C", "G": "C", "K_s": "K", "K_c": "K"}.get(key, key)
        e = _linearization_expr(self.model, base)
        if e is None or ca.depends_on(e, self.model.t):
            return None
        if key in ("D", "K_s"):
            e = 0.5 * (e + e.T)
        elif key in ("G", "K_c"):
            e = 0.5 * (e - e.T)
        return ca.simplify(e) if key != base else e

    def get(self, key, numeric=False):
        """``(SymPy matrix or None, structural non-zeros or None)``; ``numeric``: the structure only."""
        e = self._sx(key)
        if e is None:
            return None, None
        structure = np.array([[not e[i, j].is_zero() for j in range(e.shape[1])] for i in range(e.shape[0])],
                             bool)
        if numeric or _instructions(e, ca.symvar(e)) > MAX_INSTRUCTIONS:
            return None, structure
        S = to_sympy(e)
        if sum(typeset.tree_size(v, MAX_MATRIX_TREE) for v in S) > MAX_MATRIX_TREE:
            return None, structure
        S = typeset.drop_matrix_noise(S)
        structure &= np.array([[v != 0 for v in row] for row in S.tolist()], bool).reshape(structure.shape)
        return S.applyfunc(self._readable), structure

    def _readable(self, e):
        if e not in self.memo:
            self.memo[e] = typeset.readable(e, (), rational=True)
        return self.memo[e]


def _linearization_expr(model, key):
    """The symbolic output ``key`` of the linearization Function (SX of t, p)."""
    f = model.linearization_function()
    names = f.name_out()
    if key not in names:
        return None
    t, p = model.t, model.p
    return ca.SX(f(t, p)[names.index(key)]) if len(names) > 1 else ca.SX(f(t, p))


def eigen_table(lin):
    an = lin.analysis()
    tol = an["tolerance"]
    struct = [complex(*z) for z in an["structural"]]
    rows = []
    for z in lin.eigenvalues:
        wn = abs(z)
        is_struct = any(abs(z - s) <= 1e-12 * max(1.0, abs(s)) for s in struct)
        rows.append({"re": f"{z.real:.6g}", "im": f"{z.imag:.6g}", "wn": f"{wn:.6g}",
                     "hz": f"{wn / (2 * math.pi):.6g}",
                     "zeta": f"{-z.real / wn + 0.0:.4g}" if wn > tol and not is_struct else "",
                     "kind": "structural" if is_struct else ("oscillatory" if abs(z.imag) > tol else "real")})
    return rows, an


def _g(v):
    return "0" if v == 0 else f"{v:.6g}"


def mode_table(lin, limit=MAX_COMPONENTS):
    """The mode-shape section: for each vibration mode (by frequency) its
    frequency, damping ratio and dominant eigenvector components (above
    mode_shapes.DOMINANT of the largest, which is 1; the ``limit`` largest
    of them, listed in state order), each as Re, Im, modulus and phase."""
    out = []
    for k, s in enumerate(mode_shapes(lin), start=1):
        dom = s.dominant()
        keep = sorted(sorted(range(len(dom)), key=lambda i: -abs(dom[i][1]))[:limit])
        comps = []
        for i in keep:
            name, c = dom[i]
            re_, im_ = (0.0 if abs(x) < 1e-12 else x for x in (c.real, c.imag))
            comps.append({"state": name, "re": _g(re_), "im": _g(im_), "mag": _g(abs(c)),
                          "phase": _g(round(math.degrees(math.atan2(im_, re_)), 4) + 0.0)})
        out.append({"index": k, "wn": f"{s.frequency_rad_s:.6g}", "hz": f"{s.frequency_hz:.6g}",
                    "zeta": f"{s.damping_ratio + 0.0:.4g}", "components": comps,
                    "omitted": len(dom) - len(keep)})
    return out


def response_length(an):
    """The default length of the response: six periods 2 pi / |lambda| of the
    slowest oscillating mode or three time constants 1 / sigma of the slowest
    non-oscillating decay (a damper's or fuel's real eigenvalue -sigma),
    whichever is longer; 10 s without either; clipped to [1, 2000] s."""
    freqs = [md["frequency_rad_s"] for md in an["modes"] if md["frequency_rad_s"] > 0]
    rates = [r for r in an.get("decay_rates", []) if r > 0]
    cand = [6 * 2 * math.pi / min(freqs)] if freqs else []
    cand += [3.0 / min(rates)] if rates else []
    return float(min(max(max(cand) if cand else 10.0, 1.0), 2000.0))


def response(model, params, lin, t_end=None, kick=None):
    """Simulate from the operating point with every speed kicked; returns
    (png bytes, description) or (None, reason)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from ..core.linearize import operating_point_expr

    an = lin.analysis()
    if t_end is None:
        t_end = response_length(an)
    dt = t_end / SAMPLES
    eq = model.equations()
    nq = eq.q.numel()
    x0 = np.array(lin.x0, float)
    init = {}
    for k, s in enumerate(model.speeds):
        base = x0[nq + k]
        init[s.name] = base + (kick if kick is not None else 1e-3 * (1.0 + abs(base)))
    from ..analysis.simulate import integration_default
    tr = model.simulate(t_end, dt, params=params, init=init, rtol=integration_default("rtol", RESPONSE_RTOL),
                        atol=integration_default("atol", RESPONSE_ATOL))
    xt, _, _ = operating_point_expr(model, eq)
    p = model.param_vector(params)
    fop = ca.Function("op", [eq.t, eq.p], [xt]).map(len(tr.t))
    Xop = np.array(fop(tr.t, np.tile(p, (len(tr.t), 1)).T), float).T
    dev = tr.x - Xop
    fig, ax = plt.subplots(3, 1, figsize=(9, 8.5), sharex=True)
    legend = len(model.coords) <= 10
    for k, c in enumerate(model.coords):
        ax[0].plot(tr.t, dev[:, k], label=c.name)
    for k, s in enumerate(model.speeds):
        ax[1].plot(tr.t, dev[:, nq + k], label=s.name)
    E = tr.energy["jacobi"] if lin.time_varying or np.ptp(tr.energy["jacobi"]) < np.ptp(tr.energy["E"]) \
        else tr.energy["E"]
    ax[2].plot(tr.t, (E - E[0]) / max(abs(E[0]), 1e-300), color="k")
    ax[0].set_ylabel("coordinates - operating point")
    ax[1].set_ylabel("speeds - operating point")
    ax[2].set_ylabel("relative energy change")
    ax[2].set_xlabel("t [s]")
    for a in ax[:2]:
        if legend:
            a.legend(fontsize=7, ncol=3, loc="upper right")
    for a in ax:
        a.grid(True, alpha=0.3)
    fig.suptitle(f"{model.name}: response to a kick of every speed")
    fig.subplots_adjust(left=0.11, right=0.98, bottom=0.06, top=0.95, hspace=0.08)   # tight_layout draws twice
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=90)
    plt.close(fig)
    what = (f"Nonlinear simulation (CVODES) from the operating point with every speed increased by "
            f"{'1e-3 (1 + |speed|)' if kick is None else f'{kick:g}'}, to t = {t_end:.4g} s "
            f"(six periods of the slowest mode or three time constants of the slowest decay, "
            f"whichever is longer); deviations from the steady motion and the relative "
            f"change of the conserved energy (Jacobi integral for rheonomic models).")
    return buf.getvalue(), what


def build(model, outdir, params=None, t_end=None, kick=None, model_name=None):
    """Write ``outdir/index.html`` (and ``response.png``); returns the HTML path."""
    from jinja2 import Environment, FileSystemLoader, select_autoescape
    if t_end is not None:
        finite_number(t_end, "the response length t_end", gt=0)
    if kick is not None:
        finite_number(kick, "the kick")
    model, params = model.rebuilt_for(params)
    pv = model.resolve_params(params)
    names = typeset.model_symbol_names(model)
    with progress.stage(f"report of {model.name}: deriving and linearizing"):
        eq = model.equations()
        lin = model.linearize(params=params)

    def simulated():
        try:
            with budget.phase(f"simulating the response of {model.name}", RESPONSE_BUDGET):
                return response(model, params, lin, t_end, kick)
        except FlexgenError as exc:
            return None, f"The simulation stopped: {exc}"

    with Background(simulated) as job:          # on the second core while this one typesets
        with progress.stage("typesetting the energies and equations"):
            blocks_e = energies(model, names)
            blocks_n = nonlinear(model, names)
            blocks_l = linearized(model, lin, names, pv)
        rows, an = eigen_table(lin)
        shapes = mode_table(lin)
        with progress.stage("simulating the response"):
            png, what = job.result()
    env = Environment(loader=FileSystemLoader(os.path.join(os.path.dirname(__file__), "templates")),
                      autoescape=select_autoescape(["html", "j2"]))
    tpl = env.get_template("report.html.j2")
    values = {p.name: p for p in model.params}
    html_text = tpl.render(
        model=model, name=model_name or model.name, version=__version__, eq=eq,
        options=model.options, notes=model.notes, parts=model.parts,
        params=[{"p": p, "value": pv[p.name], "tex": typeset.mathml(names[p.name], False)}
                for p in model.params],
        structurals=model.structurals,
        states=[{"s": s, "tex": typeset.mathml(names[s.name], False)} for s in model.coords + model.speeds],
        inputs=[{"s": s, "tex": typeset.mathml(names[s.name], False)} for s in model.inputs],
        energies=blocks_e, nonlinear=blocks_n, linearized=blocks_l, large=eq.nx > SMALL_NX,
        eigen=rows, analysis=an, verdict=an["verdict"], shapes=shapes, dominant=DOMINANT,
        max_components=MAX_COMPONENTS,
        op=[(n, v) for n, v in zip(lin.states, lin.x0) if v], op_doc=(model.operating_point.doc
                                                                       if model.operating_point else ""),
        png=base64.b64encode(png).decode() if png else None, response_text=what,
        escape=html.escape, values=values)
    if png:
        write_bytes(os.path.join(outdir, "response.png"), png)
    path = os.path.join(outdir, "index.html")
    write_text(path, html_text)
    return path
