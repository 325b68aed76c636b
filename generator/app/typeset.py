"""LaTeX and MathML for reports: symbol names, readable SymPy forms,
numeric matrices.

Names follow the model conventions: ``<part>_<coord>`` coordinates become
``coord`` with the part as a subscript (``core_th1`` -> theta_{core,1},
``core_w2`` -> omega_{core,2}), a speed ``..._dot`` gets a dot, parameter
names split into a (Greek, when spelled out) base and a subscript
(``Gamma2`` -> Gamma_2, ``EI_flap`` -> EI_flap).  MathML comes from
``latex2mathml`` (pure Python, so a report needs no JavaScript or CDN).
"""
import re

import numpy as np
import sympy as sp

GREEK = ("alpha", "beta", "gamma", "delta", "epsilon", "zeta", "eta", "theta", "iota", "kappa",
         "lambda", "mu", "nu", "xi", "pi", "rho", "sigma", "tau", "upsilon", "phi", "chi", "psi",
         "omega")
_SHORT = {"th": r"\theta", "w": r"\omega", "angle": r"\theta"}
_TOKEN = re.compile(r"^([A-Za-z]+?)(\d*)$")
#: Expressions with functions (trigonometric terms of M(q)) and fewer SymPy
#: operations than this are passed to trig_reduce(); rational ones to cancel/factor only
#: (sympy.simplify, used before, took most of a report's time).
CHEAP_OPS = 40
#: tidy(): a coefficient within this relative distance of a rational with a
#: denominator up to MAX_DENOMINATOR is shown as that rational, and a term
#: below this times the largest term of its sum is dropped (Gauss quadrature
#: and the double-precision arithmetic of the derivation are exact to ~1e-15).
TIDY_RTOL = 1e-12
MAX_DENOMINATOR = 1000
#: significant digits of the coefficients that are not near a rational
DISPLAY_DIGITS = 6
#: Rational expressions (no functions) below this size and with at most
#: RATIONAL_SYMBOLS symbols are put over a common denominator and factored
#: (sympy.cancel, sympy.factor), when asked for (matrix entries).
RATIONAL_OPS = 80
RATIONAL_SYMBOLS = 8
#: readable() tries collect(expand()) in the preferred symbols only below this
#: many operations: expanding products of trigonometric sums grows fast (the
#: kinetic energy of hub_hinged_panels, 1173 operations, expands to 26,000 in
#: 18 s; collecting seltzer1973_angle's in its 9 speeds took 21 s).
COLLECT_OPS = 150


def tree_size(expr, limit=None):
    """Nodes of ``expr`` as a tree (what printing and count_ops traverse),
    counted on the shared DAG in linear time; stops past ``limit``.  An SX
    expression converted with its shared subexpressions (a linear solve)
    can be small as a DAG and exponential as a tree."""
    memo = {}
    stack = [(expr, False)]
    while stack:
        e, done = stack.pop()
        key = id(e)
        if key in memo:
            continue
        if not done:
            stack.append((e, True))
            stack.extend((a, False) for a in e.args if id(a) not in memo)
            continue
        memo[key] = 1 + sum(memo[id(a)] for a in e.args)
        if limit is not None and memo[key] > limit:
            return memo[key]
    return memo[id(expr)]


def _base(word, short=False):
    """LaTeX of a letter run: Greek names spelled out, a Greek prefix
    (``rhoA`` -> rho A), or the letters themselves."""
    if short and word in _SHORT:
        return _SHORT[word]
    low = word.lower()
    if low in GREEK:
        return "\\" + (word if word[0].isupper() and word[1:].islower() else low)
    for g in sorted(GREEK, key=len, reverse=True):
        if word.startswith(g) and len(word) > len(g):
            return "\\" + g + " " + word[len(g):]
    if len(word) > 2:
        return r"\mathrm{" + word + "}"
    return word


def _word(token, short=False):
    m = _TOKEN.match(token)
    if not m:
        return r"\mathrm{" + token.replace("_", r"\_") + "}", ""
    letters, digits = m.groups()
    return _base(letters, short), digits


def latex_name(name, coordinate=False):
    """LaTeX for a parameter, input or state name."""
    dot = coordinate and name.endswith("_dot")
    if dot:
        name = name[:-4]
    parts = name.split("_")
    if coordinate and len(parts) >= 2:
        part, coord = parts[0], "_".join(parts[1:])
        base, idx = _word(coord.replace("_", ""), short=True)
        sub = r"\mathrm{" + part + "}" + ("," + idx if idx else "")
    else:
        base, idx = _word(parts[0])
        rest = [r"\mathrm{" + p + "}" for p in parts[1:]]
        sub = ",".join(([idx] if idx else []) + rest)
    if dot:
        base = r"\dot{" + base + "}"
    return base + ("_{" + sub + "}" if sub else "")


def model_symbol_names(model):
    """``{name: latex}`` for every state, input and parameter of ``model``."""
    out = {"t": "t"}
    for s in model.coords + model.speeds:
        out[s.name] = latex_name(s.name, coordinate=True)
    for s in model.inputs:
        out[s.name] = latex_name(s.name)
    for p in model.params:
        out[p.name] = latex_name(p.name)
    return out


def _near_rational(v):
    """``v`` as a SymPy Rational when within TIDY_RTOL of one with a
    denominator up to MAX_DENOMINATOR, else a Float of DISPLAY_DIGITS digits."""
    from fractions import Fraction
    f = float(v)
    r = Fraction(f).limit_denominator(MAX_DENOMINATOR)
    if abs(float(r) - f) <= TIDY_RTOL * abs(f):
        return sp.Rational(r.numerator, r.denominator)
    return sp.Float(f, DISPLAY_DIGITS)


def _coefficient(term):
    c, _ = term.as_coeff_Mul()
    return abs(float(c)) if c.is_number else 1.0


def _drop_noise(expr):
    """Drop, in every sum, the terms whose numeric coefficient is below
    TIDY_RTOL times the largest coefficient of that sum (quadrature noise
    such as 8.3e-17 beside terms of order 1)."""
    if expr.is_Atom:
        return expr
    args = [_drop_noise(a) for a in expr.args]
    if expr.is_Add:
        big = max((_coefficient(a) for a in args), default=0.0)
        args = [a for a in args if _coefficient(a) >= TIDY_RTOL * big] or [sp.Integer(0)]
    return expr.func(*args)


def drop_matrix_noise(S):
    """``S`` (a SymPy matrix) without the top-level terms whose numeric
    coefficient is below TIDY_RTOL times the largest coefficient of any
    entry: an off-diagonal 2e-17 L rhoA of a beam's mass matrix (Gauss
    quadrature of orthogonal modes) beside the diagonal L rhoA is 0."""
    terms = [[sp.Add.make_args(e) for e in row] for row in S.tolist()]
    big = max((_coefficient(t) for row in terms for ts in row for t in ts if t != 0), default=0.0)
    keep = lambda ts: sp.Add(*[t for t in ts if _coefficient(t) >= TIDY_RTOL * big])
    return sp.Matrix([[keep(ts) for ts in row] for row in terms])


def tidy(expr):
    """A SymPy expression for display: quadrature and rounding noise terms
    dropped (:func:`_drop_noise`), coefficients that are rationals up to
    rounding shown as rationals (0.49999999999999994 -> 1/2), the others with
    DISPLAY_DIGITS significant digits."""
    expr = _drop_noise(sp.sympify(expr))
    floats = expr.atoms(sp.Float)
    return expr.xreplace({f: _near_rational(f) for f in floats}) if floats else expr


def trig_reduce(expr):
    """A cheap stand-in for ``sympy.simplify`` on the trigonometric
    polynomials of mechanics (20x faster on double_pendulum's T, M and f, with
    the same result): expand, sin^2 a -> 1 - cos^2 a, expand, products of
    sines and cosines to sums and differences of angles (Fu's TR10i), common
    factors out."""
    from sympy.simplify.fu import TR10i
    e = sp.expand(expr)
    for a in {x.args[0] for x in e.atoms(sp.sin)}:
        e = e.subs(sp.sin(a) ** 2, 1 - sp.cos(a) ** 2)
    return sp.factor_terms(TR10i(sp.expand(e)))


def readable(expr, prefer=(), rational=False):
    """A readable form of a SymPy expression: the smallest (by operation
    count) of the expression as converted, its collection in the symbols
    ``prefer`` (e.g. the speeds) and, when cheap, :func:`trig_reduce` of an
    expression with functions or ``factor(cancel())`` of a rational one
    (with ``rational``, of any small rational expression), each first made
    :func:`tidy`."""
    expr = tidy(expr)
    cands = [expr]
    ops = sp.count_ops(expr)
    if prefer and ops < COLLECT_OPS:
        try:
            cands.append(sp.collect(sp.expand(expr), list(prefer)))
        except (TypeError, ValueError):       # pragma: no cover - sympy corner cases
            pass
    functions = bool(expr.atoms(sp.Function))
    if functions and ops < CHEAP_OPS:
        cands.append(trig_reduce(expr))
    elif not functions and (ops < CHEAP_OPS or rational) and ops < RATIONAL_OPS \
            and len(expr.free_symbols) <= RATIONAL_SYMBOLS:
        cands.append(sp.factor(sp.cancel(expr)))      # rational: cancel and factor suffice
    return min(cands, key=sp.count_ops)


def latex(expr, names):
    """LaTeX of a SymPy expression with ``names`` {symbol name: latex};
    long fractions are printed as a coefficient times the numerator.  Floats
    are shown as :func:`tidy` shows them, also those that arose after it
    (factoring 0.739 L + 0.739 R out of a sum leaves 1.0 L: printed L)."""
    floats = expr.atoms(sp.Float)
    if floats:
        expr = expr.xreplace({f: _near_rational(f) for f in floats})
    table = {s: names.get(s.name, latex_name(s.name)) for s in expr.free_symbols}
    return sp.latex(expr, symbol_names=table, long_frac_ratio=2)


def _split_terms(expr, limit, names):
    """``[(term, latex)]``: the top-level terms of ``expr``, each printed once;
    a term whose LaTeX is longer than ``limit`` and that is a product with one
    sum among its factors is distributed over it (a mass times the sum of
    three squared velocity components becomes three terms).  A product of
    two or more sums (a modal mass times two modal velocity combinations)
    stays whole: distributing it would print n^2 terms for n."""
    out = []
    for term in sp.Add.make_args(expr):
        tex = latex(term, names)
        if len(tex) > limit and sum(isinstance(f, sp.Add) for f in sp.Mul.make_args(term)) == 1:
            parts = sp.Add.make_args(sp.expand(term, deep=False, power_base=False, power_exp=False,
                                               multinomial=False, log=False))
            if len(parts) > 1:
                out.extend((p, latex(p, names)) for p in parts)
                continue
        out.append((term, tex))
    return out


def _join(texs):
    """LaTeX of a sum from the LaTeX of its terms."""
    return texs[0] + "".join(" " + t if t.startswith("-") else " + " + t for t in texs[1:])


def latex_lines(lhs, expr, names, width=160):
    """``lhs = expr`` as a list of LaTeX lines (each a separate display): a
    long sum is broken between terms so that a line's LaTeX stays near
    ``width`` characters.  Each term is printed once (printing is most of a
    report's typesetting time)."""
    terms = _split_terms(expr, width, names)
    if len(terms) == 1:
        return [f"{lhs} = {terms[0][1]}"]
    lines, cur, size = [], [], 0
    for _, tex in terms:
        if cur and size + len(tex) > width:
            lines.append(cur)
            cur, size = [], 0
        cur.append(tex)
        size += len(tex)
    lines.append(cur)
    out = []
    for k, chunk in enumerate(lines):
        body = _join(chunk)
        if k == 0:
            out.append(f"{lhs} = {body}")
        else:
            out.append(r"\qquad " + (body if body.startswith("-") else "+ " + body))
    return out


def number_latex(v, digits=4):
    """A number in LaTeX, ``digits`` significant digits, powers of ten as
    ``\\cdot 10^{k}``."""
    v = float(v)
    if v == 0.0:
        return "0"
    if not np.isfinite(v):
        return r"\mathrm{" + str(v) + "}"
    s = f"{v:.{digits}g}"
    if "e" in s:
        mant, exp = s.split("e")
        return f"{mant} \\cdot 10^{{{int(exp)}}}"
    return s


def matrix_latex(A, digits=4, rtol=1e-12):
    """A numeric matrix (or vector) as a LaTeX bracketed matrix; entries
    below ``rtol`` times the largest are rounding noise and shown as 0."""
    A = np.atleast_2d(np.asarray(A, float)).copy()
    if A.size == 0:
        return r"\left[\,\right]"
    A[np.abs(A) < rtol * np.max(np.abs(A))] = 0.0
    rows = [" & ".join(number_latex(v, digits) for v in row) for row in A]
    return r"\left[\begin{matrix}" + r" \\ ".join(rows) + r"\end{matrix}\right]"


def mathml(tex, display=True):
    """MathML of a LaTeX string (latex2mathml).  ``display``: a left-aligned
    display line (inline MathML in full size, ``displaystyle``)."""
    from latex2mathml.converter import convert
    out = convert(tex, display="inline")
    if display:
        out = out.replace("<math ", '<math displaystyle="true" ', 1)
    return out
