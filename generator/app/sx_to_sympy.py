"""CasADi SX expressions as SymPy expressions (for typesetting, and for
cross-checks against an independent SymPy derivation).

The SX graph is walked instruction by instruction: the expression becomes a
``casadi.Function`` of its free symbols, whose algorithm is a straight-line
program (``n_instructions``, ``instruction_id/input/output/constant``); each
instruction is replayed on SymPy objects.  Shared subexpressions are built
once and reused, so the SymPy tree is exactly the SX tree.  Constants become
exact integers or rationals when they are (e.g. the 1/2 of an energy),
otherwise 17-digit floats, so nothing is rounded.
"""
from fractions import Fraction

import casadi as ca
import sympy as sp

from ..core.errors import ModelDefinitionError

_UNARY = {
    ca.OP_ASSIGN: lambda a: a, ca.OP_NEG: lambda a: -a, ca.OP_SQ: lambda a: a ** 2,
    ca.OP_TWICE: lambda a: 2 * a, ca.OP_INV: lambda a: 1 / a, ca.OP_SQRT: sp.sqrt,
    ca.OP_SIN: sp.sin, ca.OP_COS: sp.cos, ca.OP_TAN: sp.tan, ca.OP_ASIN: sp.asin,
    ca.OP_ACOS: sp.acos, ca.OP_ATAN: sp.atan, ca.OP_SINH: sp.sinh, ca.OP_COSH: sp.cosh,
    ca.OP_TANH: sp.tanh, ca.OP_ASINH: sp.asinh, ca.OP_ACOSH: sp.acosh, ca.OP_ATANH: sp.atanh,
    ca.OP_EXP: sp.exp, ca.OP_LOG: sp.log, ca.OP_FABS: sp.Abs, ca.OP_SIGN: sp.sign,
    ca.OP_ERF: sp.erf, ca.OP_FLOOR: sp.floor, ca.OP_CEIL: sp.ceiling,
    ca.OP_LOG1P: lambda a: sp.log(1 + a), ca.OP_EXPM1: lambda a: sp.exp(a) - 1,
    ca.OP_NOT: lambda a: sp.Piecewise((1, sp.Eq(a, 0)), (0, True)),
}
_BINARY = {
    ca.OP_ADD: lambda a, b: a + b, ca.OP_SUB: lambda a, b: a - b, ca.OP_MUL: lambda a, b: a * b,
    ca.OP_DIV: lambda a, b: a / b, ca.OP_POW: lambda a, b: a ** b, ca.OP_CONSTPOW: lambda a, b: a ** b,
    ca.OP_ATAN2: sp.atan2, ca.OP_FMIN: sp.Min, ca.OP_FMAX: sp.Max,
    ca.OP_HYPOT: lambda a, b: sp.sqrt(a ** 2 + b ** 2), ca.OP_FMOD: sp.Mod,
    ca.OP_COPYSIGN: lambda a, b: sp.Abs(a) * sp.sign(b),
    ca.OP_IF_ELSE_ZERO: lambda c, a: sp.Piecewise((a, sp.Ne(c, 0)), (0, True)),
    ca.OP_LT: lambda a, b: sp.Piecewise((1, sp.Lt(a, b)), (0, True)),
    ca.OP_LE: lambda a, b: sp.Piecewise((1, sp.Le(a, b)), (0, True)),
    ca.OP_EQ: lambda a, b: sp.Piecewise((1, sp.Eq(a, b)), (0, True)),
    ca.OP_NE: lambda a, b: sp.Piecewise((1, sp.Ne(a, b)), (0, True)),
    ca.OP_AND: lambda a, b: sp.Piecewise((1, sp.And(sp.Ne(a, 0), sp.Ne(b, 0))), (0, True)),
    ca.OP_OR: lambda a, b: sp.Piecewise((1, sp.Or(sp.Ne(a, 0), sp.Ne(b, 0))), (0, True)),
}


def number(v):
    """An exact SymPy number for ``v``: Integer, a Rational with a small
    denominator that equals ``v`` exactly as a double, else a 17-digit Float."""
    v = float(v)
    if v.is_integer() and abs(v) < 2.0 ** 53:
        return sp.Integer(int(v))
    f = Fraction(v).limit_denominator(10000)
    if float(f) == v:
        return sp.Rational(f.numerator, f.denominator)
    return sp.Float(v, 17)


def symbols_of(expr):
    """``{name: sympy.Symbol}`` for the free SX symbols of ``expr``."""
    return {s.name(): sp.Symbol(s.name(), real=True) for s in ca.symvar(ca.SX(expr))}


class _Sum:
    """The terms of a sum not yet handed to SymPy: adding N terms one at a time
    costs O(N^2) in SymPy's flattening, building ``Add(*terms)`` once does not."""
    __slots__ = ("terms",)

    def __init__(self, terms):
        self.terms = terms


def _terms(w):
    return w.terms if isinstance(w, _Sum) else [w]


def _value(w):
    return sp.Add(*w.terms) if isinstance(w, _Sum) else w


def _reads(f):
    """For each instruction of ``f``, how many later instructions read its result."""
    n = f.n_instructions()
    reads, writer = [0] * n, {}
    for k in range(n):
        op = f.instruction_id(k)
        if op not in (ca.OP_INPUT, ca.OP_CONST):
            for w in f.instruction_input(k)[:1 if op in _UNARY or op == ca.OP_OUTPUT else 2]:
                if w in writer:
                    reads[writer[w]] += 1
        if op != ca.OP_OUTPUT:
            writer[f.instruction_output(k)[0]] = k
    return reads


def to_sympy(expr, symbols=None):
    """SymPy ``Matrix`` (same shape) of the SX ``expr``.  ``symbols`` maps
    SX symbol names to SymPy objects (default: real Symbols of the same
    names); a mapping may substitute any SymPy expression."""
    expr = ca.SX(expr)
    syms = ca.symvar(expr)
    table = symbols_of(expr)
    table.update(symbols or {})
    inp = ca.vertcat(*syms) if syms else ca.SX(0, 1)
    f = ca.Function("to_sympy", [inp], [expr])
    reads = _reads(f)
    work = {}
    nz = [sp.Integer(0)] * expr.nnz()
    for k in range(f.n_instructions()):
        op = f.instruction_id(k)
        o, i = f.instruction_output(k), f.instruction_input(k)
        if op == ca.OP_INPUT:
            work[o[0]] = table[syms[i[1]].name()]
        elif op == ca.OP_OUTPUT:
            nz[o[1]] = _value(work[i[0]])
        elif op == ca.OP_CONST:
            work[o[0]] = number(f.instruction_constant(k))
        elif op in (ca.OP_ADD, ca.OP_SUB):
            a, b = _terms(work[i[0]]), _terms(work[i[1]])
            work[o[0]] = _Sum(a + (b if op == ca.OP_ADD else [-t for t in b]))
            if reads[k] != 1:                     # shared: one SymPy sum, built once
                work[o[0]] = _value(work[o[0]])
        elif op in _UNARY:
            work[o[0]] = _UNARY[op](_value(work[i[0]]))
        elif op in _BINARY:
            work[o[0]] = _BINARY[op](_value(work[i[0]]), _value(work[i[1]]))
        else:
            raise ModelDefinitionError(f"cannot convert CasADi operation {op} to SymPy")
    out = sp.zeros(expr.size1(), expr.size2())
    rows, cols = expr.sparsity().get_triplet()
    for n, (r, c) in enumerate(zip(rows, cols)):
        out[r, c] = nz[n]
    return out


def scalar(expr, symbols=None):
    """:func:`to_sympy` of a 1x1 expression, as a SymPy scalar."""
    return to_sympy(expr, symbols)[0, 0]
