"""SI unit strings (``"kg*m^2"``, ``"N*m*s/rad"``, ``"kg/(m^2*s)"``) ->
the exponents of FMI's ``<BaseUnit>`` (kg, m, s, A, K, mol, cd, rad) and a
factor.

Units are products and quotients of symbols with optional ``^`` exponents
and parentheses.  :func:`base_unit` returns ``None`` for a unit it cannot
map (an unknown symbol, or a fractional exponent such as the ``kg^0.5`` of
mass-normalized modal coordinates: FMI's exponents are integers); the FMU
then declares that unit without a BaseUnit, which the standard allows.
"""
import math
import re

#: FMI's base units, in the order of the BaseUnit attributes.
BASE = ("kg", "m", "s", "A", "K", "mol", "cd", "rad")
#: symbol -> (factor, exponents) of the symbols understood besides BASE.
DERIVED = {
    "N": (1.0, {"kg": 1, "m": 1, "s": -2}),
    "Pa": (1.0, {"kg": 1, "m": -1, "s": -2}),
    "J": (1.0, {"kg": 1, "m": 2, "s": -2}),
    "W": (1.0, {"kg": 1, "m": 2, "s": -3}),
    "Hz": (1.0, {"s": -1}),
    "V": (1.0, {"kg": 1, "m": 2, "s": -3, "A": -1}),
    "g": (1e-3, {"kg": 1}),
    "km": (1e3, {"m": 1}),
    "min": (60.0, {"s": 1}),
    "h": (3600.0, {"s": 1}),
    "deg": (math.pi / 180.0, {"rad": 1}),
}
_TOKEN = re.compile(r"\s*(?:([A-Za-z]+)|(\d+(?:\.\d*)?)|([*/^()-]))")


def _tokens(unit):
    pos, out = 0, []
    while pos < len(unit):
        m = _TOKEN.match(unit, pos)
        if not m or m.end() == pos:
            return None
        out.append(m.group(1) or m.group(2) or m.group(3))
        pos = m.end()
    return out


class _Parser:
    """Recursive descent: product := factor (("*" | "/") factor)*;
    factor := atom ("^" ["-"] number)?; atom := symbol | "1" | "(" product ")"."""

    def __init__(self, toks):
        self.toks, self.k = toks, 0

    def peek(self):
        return self.toks[self.k] if self.k < len(self.toks) else None

    def take(self):
        self.k += 1
        return self.toks[self.k - 1]

    def product(self):
        f, e = self.factor()
        while self.peek() in ("*", "/"):
            sign = 1 if self.take() == "*" else -1
            f2, e2 = self.factor()
            f *= f2 ** sign
            for b, n in e2.items():
                e[b] = e.get(b, 0) + sign * n
        return f, e

    def factor(self):
        f, e = self.atom()
        if self.peek() == "^":
            self.take()
            sign = -1.0 if self.peek() == "-" and self.take() else 1.0
            n = sign * float(self.take())
            f = f ** n
            e = {b: v * n for b, v in e.items()}
        return f, e

    def atom(self):
        t = self.take()
        if t == "(":
            out = self.product()
            if self.take() != ")":
                raise ValueError("unbalanced parenthesis")
            return out
        if t == "1":
            return 1.0, {}
        if t in BASE:
            return 1.0, {t: 1}
        if t in DERIVED:
            f, e = DERIVED[t]
            return f, dict(e)
        raise ValueError(f"unknown unit symbol {t!r}")


def base_unit(unit):
    """``(factor, {base: exponent})`` of ``unit`` (integer exponents, zeros
    dropped), or ``None`` if it cannot be mapped (see the module docstring)."""
    toks = _tokens(str(unit))
    if not toks:
        return None
    try:
        p = _Parser(toks)
        f, e = p.product()
        if p.k != len(toks):
            return None
    except (ValueError, IndexError, TypeError):
        return None
    if any(abs(v - round(v)) > 1e-12 for v in e.values()):
        return None
    return f, {b: int(round(e[b])) for b in BASE if b in e and round(e[b]) != 0}


def base_unit_attrs(unit):
    """The attributes of ``<BaseUnit>`` for ``unit`` as ``[(name, text)]``
    (exponents, then ``factor`` unless it is 1), or ``None``."""
    bu = base_unit(unit)
    if bu is None:
        return None
    factor, exps = bu
    attrs = [(b, str(n)) for b, n in exps.items()]
    if factor != 1.0:
        attrs.append(("factor", repr(factor)))
    return attrs
