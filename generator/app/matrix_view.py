"""Compact views of the linearized matrices in the report (issue 16 item 6a).

A matrix of up to :data:`ONE_BLOCK` rows and columns is one table; a larger
one is shown as a map of its blocks (which families couple) and its
non-zero blocks: rows and columns are grouped by
family (the state name without its index, :func:`part_of`: ``beam_y3`` ->
``beam_y``; coordinates, speeds and inputs apart), and each block that is not zero is an
HTML table with the state names on its rows and columns; an identity block
is named, not drawn.  A symmetric
matrix shows its diagonal and upper blocks only, and the upper triangle of
its diagonal blocks; a skew-symmetric one likewise (the rest is the negated
transpose).  Structure comes from the symbolic matrix when there is one (a
coupling that vanishes only at the parameter values used is still shown).

Numeric entries have 6 significant digits, and rounding noise (below
:data:`NOISE` of the largest entry) is 0.  Symbolic entries are typeset
(:func:`generator.app.typeset.readable`, near-rationals as rationals), and
an entry whose LaTeX is longer than :data:`WIDE` characters is replaced by
``c_k``, defined once in a legend under the matrix (equal entries share it).
"""
import numpy as np

from . import typeset

#: LaTeX length above which a symbolic entry is abbreviated with a legend.
WIDE = 40
#: A matrix with at most this many rows and columns is shown whole (one block).
ONE_BLOCK = 10
#: Entries below this times the largest |entry| are rounding noise (0).
NOISE = 1e-12


def part_of(name):
    """The family of a state or input name: the name without ``_dot`` and its
    trailing index (``beam_y3_dot`` -> ``beam_y``, ``hub_th1`` -> ``hub_th``,
    ``hub_w2`` -> ``hub_w``), so that a beam's two bending directions, a hub's
    angles and its rates are blocks of their own."""
    base = name[:-4] if name.endswith("_dot") else name
    stem = base.rstrip("0123456789").rstrip("_")
    return stem or base


def groups(names, kinds):
    """``[(label, [indices])]``: indices grouped by (family, kind) in order of
    first appearance; a matrix of at most :data:`ONE_BLOCK` rows and columns
    is one block (the caller's choice).  Speeds of coordinates are labelled
    ``<family>_dot``."""
    out = {}
    for k, (n, kind) in enumerate(zip(names, kinds)):
        out.setdefault((part_of(n), kind), []).append(k)
    return [(part + ("_dot" if names[idx[0]].endswith("_dot") else ""), idx) for (part, kind), idx in out.items()]


def _num(v):
    return "0" if v == 0 else f"{v:.6g}"


class _Legend:
    """The abbreviations c_1, c_2, ... of wide symbolic entries (equal entries share one)."""

    def __init__(self, names):
        self.names, self.items, self.seen = names, [], {}

    def cell(self, expr):
        tex = typeset.latex(expr, self.names)
        if len(tex) <= WIDE:
            return typeset.mathml(tex, False)
        if expr not in self.seen:
            sym = f"c_{{{len(self.items) + 1}}}"
            self.seen[expr] = sym
            self.items.append((typeset.mathml(sym, False), typeset.mathml(f"{sym} = {tex}")))
        return typeset.mathml(self.seen[expr], False)


def view(title, key, A, rows, cols, row_kinds, col_kinds, symmetry=None, symbolic=None, names=None,
         structure=None):
    """The report block of matrix ``key`` = ``A`` (numeric): its non-zero
    blocks as tables.  ``rows``/``cols``: names; ``*_kinds``: "coordinates",
    "speeds", "inputs" (grouping); ``symmetry``: None, "symmetric" or "skew";
    ``symbolic``: a SymPy matrix of the same shape shown instead of the
    numbers (``names``: symbol name -> LaTeX); ``structure``: a boolean mask
    of the structurally non-zero entries (default: the non-zero numbers)."""
    A = np.asarray(A, float).reshape(len(rows), len(cols))
    scale = float(np.max(np.abs(A))) if A.size else 0.0
    An = np.where(np.abs(A) <= NOISE * scale, 0.0, A)
    nz = np.asarray(structure, bool).reshape(A.shape).copy() if structure is not None else (An != 0)
    if symbolic is None:
        nz &= ~((A != 0) & (An == 0))              # rounding noise is a zero, like a structural one
    if symbolic is not None:
        for i, j in zip(*np.nonzero(nz)):
            nz[i, j] = symbolic[i, j] != 0
    if len(rows) <= ONE_BLOCK and len(cols) <= ONE_BLOCK:
        rg, cg = [("", list(range(len(rows))))], [("", list(range(len(cols))))]
    else:
        rg = groups(rows, row_kinds)
        cg = rg if symmetry else groups(cols, col_kinds)
    legend = _Legend(names or {})
    blocks = []
    grid = [[bool(nz[np.ix_(ri, ci)].any()) for _, ci in cg] for _, ri in rg]
    for bi, (rl, ri) in enumerate(rg):
        for bj, (cl, ci) in enumerate(cg):
            if symmetry and bj < bi:
                continue
            where = f"{rl} \u00d7 {cl}" if rl or cl else ""
            if not grid[bi][bj]:
                continue
            vals = An[np.ix_(ri, ci)]
            if symbolic is None and len(ri) == len(ci) and np.array_equal(vals, np.eye(len(ri))):
                blocks.append({"where": where, "identity": True})
                continue
            table = []
            for a, i in enumerate(ri):
                cells = []
                for b, j in enumerate(ci):
                    if symmetry and bi == bj and b < a:
                        cells.append("")                       # the lower triangle: given by symmetry
                    elif not nz[i, j]:
                        cells.append("\u00b7")
                    elif symbolic is not None:
                        cells.append(legend.cell(symbolic[i, j]))
                    else:
                        cells.append(_num(An[i, j]))
                table.append((rows[i], cells))
            blocks.append({"where": where, "cols": [cols[j] for j in ci], "rows": table})
    kind = {"symmetric": f"symmetric: the diagonal and upper blocks only ({key} = {key}\u1d40)",
            "skew": f"skew-symmetric: the diagonal and upper blocks only ({key} = \u2212{key}\u1d40)"}
    coupling = None
    if len(rg) > 1 or len(cg) > 1:       # the block map: which families couple
        coupling = {"cols": [c for c, _ in cg],
                    "rows": [(r, ["\u25a0" if grid[a][b] and not (symmetry and b < a) else
                                  ("\u25a1" if grid[a][b] else "") for b in range(len(cg))])
                             for a, (r, _) in enumerate(rg)]}
    return {"title": title, "key": key, "blocks": blocks, "coupling": coupling,
            "shape": f"{A.shape[0]} \u00d7 {A.shape[1]}", "symmetry": kind.get(symmetry, ""),
            "symbolic": symbolic is not None, "legend": legend.items}
