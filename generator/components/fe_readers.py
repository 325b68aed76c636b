"""Readers of FE matrices written by other tools (docs/fe_body.md, "Other
formats").  None of these files says its units, so the caller declares them
(``units=[length, mass, time]`` or "SI"); positions come from a node table
(an array of rows ``label, x, y, z`` or a CSV file with those columns),
except for DMIG files that carry GRID cards.  The DOF rows are put in the
canonical order (node-table order, then component), so every format gives
the same :class:`~generator.components.fe_data.FEData` for the same body.

* Matrix Market (``scipy.io.mmread``): M and K files plus the DOF table
  (rows ``node, component``, one per matrix row, array or CSV) or
  ``dofs_per_node`` (3 or 6: node-table order, components 1..k).
* Abaqus ``*MATRIX GENERATE`` text output, ``FORMAT=MATRIX INPUT`` (the
  ``_STIF1.mtx``, ``_MASS1.mtx`` files): data lines ``row node, row DOF,
  column node, column DOF, value``; comment lines start with ``**``; either
  triangle or both (entries given twice must agree).
* Nastran DMIG punch text: a header card ``DMIG NAME 0 IFO TIN TOUT ...`` and
  column cards ``DMIG NAME GJ CJ , G1 C1 A1, G2 C2 A2 ...``, in small (8
  character), large (``DMIG*``, 16 character, ``*`` continuations) or free
  (comma) field format, exponents with E or D; IFO 6 (symmetric: one
  triangle, or both agreeing) or 1 (square).  Several matrices may share a
  file; they are picked by name (e.g. ``MAAX``, ``KAAX``).  A blank or 0
  component is a scalar point (component 0).
"""
import csv
import os
import re

import numpy as np

from ..core.errors import DomainError, ValueTypeError
from .fe_data import from_tables
from ..core import lazy

sps = lazy.module("scipy.sparse")
sio = lazy.module("scipy.io")


def _exists(path, what):
    if not os.path.isfile(path):
        raise DomainError(f"{what} file {str(path)!r} does not exist")


def _table(value, columns, what):
    """An integer/float table from an array or a CSV file (header optional)."""
    if isinstance(value, (str, os.PathLike)):
        _exists(value, what)
        rows = []
        with open(value, newline="") as fh:
            for r in csv.reader(fh):
                if not r or r[0].strip().startswith("#"):
                    continue
                try:
                    rows.append([float(x) for x in r[:columns]])
                except ValueError:
                    if rows:
                        raise ValueTypeError(f"{what} file {str(value)!r}: bad row {r!r}") from None
        value = rows
    a = np.asarray(value, float)
    if a.ndim != 2 or a.shape[1] < columns:
        raise DomainError(f"{what}: needs rows of {columns} columns, got shape {a.shape}")
    return a[:, :columns]


def _nodes(nodes, what="node table"):
    t = _table(nodes, 4, what)
    return t[:, 0].astype(np.int64), t[:, 1:4]


def _symmetric(entries, where):
    """An N x N matrix over ``keys`` from {(row key, col key): value}: one
    triangle is mirrored; entries given twice must agree."""
    out = {}
    for (r, c), v in entries.items():
        if (c, r) in entries and r != c:
            w = entries[(c, r)]
            if abs(v - w) > 1e-12 * max(abs(v), abs(w)):
                raise DomainError(f"{where}: entry ({r}, {c}) = {v!r} but ({c}, {r}) = {w!r}: not symmetric")
        out[(r, c)] = v
        out[(c, r)] = v
    return out


def _assemble(entries, index, N):
    rows = np.array([index[r] for r, _ in entries], dtype=np.int64)
    cols = np.array([index[c] for _, c in entries], dtype=np.int64)
    vals = np.array(list(entries.values()), float)
    return sps.csr_matrix((vals, (rows, cols)), shape=(N, N))


# ---------------------------------------------------------------------------
def read_fe_matrix_market(M, K, *, nodes, attach, units, dofs=None, dofs_per_node=None, source=None):
    """FEData from Matrix Market mass and stiffness files (module docstring)."""
    where = source or f"Matrix Market {str(K)!r}"
    for p in (M, K):
        _exists(p, "Matrix Market")
    try:
        Mm, Km = (sps.csr_matrix(sio.mmread(p)) for p in (M, K))
    except (ValueError, OSError) as exc:
        raise ValueTypeError(f"{where}: not a Matrix Market file ({exc})") from None
    ids, pos = _nodes(nodes)
    if dofs is None:
        if dofs_per_node not in (3, 6):
            raise DomainError(f"{where}: give the DOF table (dofs) or dofs_per_node = 3 or 6")
        dofs = [(n, c) for n in ids for c in range(1, dofs_per_node + 1)]
    dofs = _table(dofs, 2, "DOF table").astype(np.int64)
    return from_tables(ids, pos, dofs, Mm, Km, attach, units=units, source=where)


# ---------------------------------------------------------------------------
def _abaqus_entries(path):
    _exists(path, "Abaqus matrix")
    out = {}
    with open(path) as fh:
        for ln, line in enumerate(fh, 1):
            s = line.strip()
            if not s or s.startswith("**") or s.startswith("*"):
                continue
            f = [x.strip() for x in s.rstrip(",").split(",")]
            if len(f) == 3:
                raise ValueTypeError(f"Abaqus matrix {str(path)!r} line {ln}: three fields (FORMAT=COORDINATE) "
                                     "carry no node and DOF labels; write FORMAT=MATRIX INPUT")
            if len(f) != 5:
                raise ValueTypeError(f"Abaqus matrix {str(path)!r} line {ln}: expected 'row node, row DOF, "
                                     f"column node, column DOF, value', got {s!r}")
            try:
                key = ((int(f[0]), int(f[1])), (int(f[2]), int(f[3])))
                v = float(f[4].replace("D", "E").replace("d", "e"))
            except ValueError:
                raise ValueTypeError(f"Abaqus matrix {str(path)!r} line {ln}: bad number in {s!r}") from None
            if key in out and out[key] != v:
                raise DomainError(f"Abaqus matrix {str(path)!r}: entry {key} given twice with different values")
            out[key] = v
    return out


def read_fe_abaqus(M, K, *, nodes, attach, units, source=None):
    """FEData from Abaqus ``*MATRIX GENERATE`` text files (module docstring)."""
    where = source or f"Abaqus {str(K)!r}"
    Me = _symmetric(_abaqus_entries(M), f"Abaqus matrix {str(M)!r}")
    Ke = _symmetric(_abaqus_entries(K), f"Abaqus matrix {str(K)!r}")
    return _from_entries(Me, Ke, nodes, attach, units, where)


def _from_entries(Me, Ke, nodes, attach, units, where):
    ids, pos = _nodes(nodes)
    keys = sorted({k for e in (Me, Ke) for rc in e for k in rc})
    known = set(int(i) for i in ids)
    for n, _ in keys:
        if n not in known:
            raise DomainError(f"{where}: the matrices name node {n}, which is not in the node table")
    index = {k: i for i, k in enumerate(keys)}
    N = len(keys)
    return from_tables(ids, pos, keys, _assemble(Me, index, N), _assemble(Ke, index, N), attach, units=units,
                       source=where)


# ---------------------------------------------------------------------------
def _fields(line):
    """Fields of one bulk-data line (free, small or large field format)."""
    body = line.rstrip("\n")
    if "," in body:
        return [f.strip() for f in body.split(",")]
    if body[:8].rstrip().endswith("*") or body.startswith("*"):
        return [body[:8].strip()] + [body[8 + 16 * k:24 + 16 * k].strip() for k in range(4)]
    return [body[:8].strip()] + [body[8 + 8 * k:16 + 8 * k].strip() for k in range(8)]


def _cards(path):
    """Logical bulk-data cards: (name, data fields) with continuations joined."""
    _exists(path, "DMIG")
    cards = []
    with open(path) as fh:
        for line in fh:
            if not line.strip() or line.lstrip().startswith("$"):
                continue
            f = _fields(line)
            head = f[0]
            if head.startswith("+") or head.startswith("*") or head == "":
                if not cards:
                    raise ValueTypeError(f"DMIG file {str(path)!r}: a continuation line comes first")
                cards[-1][1].extend(f[1:])
            else:
                data = f[1:]
                if "," not in line:        # fixed format: drop the continuation-marker field
                    data = data[:4] if head.endswith("*") else data[:8]
                cards.append((head.rstrip("*").upper(), data))
    return cards


def _num(s, where):
    s = s.strip().replace("D", "E").replace("d", "e")
    m = re.match(r"^([+-]?[0-9.]+)([+-][0-9]+)$", s)       # Nastran's 1.5-3 = 1.5E-3
    if m:
        s = f"{m.group(1)}E{m.group(2)}"
    try:
        return float(s)
    except ValueError:
        raise ValueTypeError(f"{where}: bad number {s!r}") from None


def _int(s, default=0):
    s = s.strip()
    return default if s == "" else int(s)


def _dmig(cards, name, path):
    where = f"DMIG file {str(path)!r}, matrix {name!r}"
    head = [c for c in cards if c[0] == "DMIG" and c[1] and c[1][0].strip().upper() == name and _int(c[1][1], -1) == 0]
    if not head:
        names = sorted({c[1][0].strip() for c in cards if c[0] == "DMIG" and c[1]})
        raise DomainError(f"DMIG file {str(path)!r}: no matrix {name!r} (it has: {', '.join(names) or 'none'})")
    ifo = _int(head[0][1][2], -1)
    if ifo not in (1, 6):
        raise DomainError(f"{where}: IFO = {ifo} (only square, 1, and symmetric, 6, matrices are read)")
    out = {}
    for cname, f in cards:
        if cname != "DMIG" or not f or f[0].strip().upper() != name or _int(f[1], -1) == 0:
            continue
        col = (_int(f[1]), _int(f[2]))
        # fields come in fours: NAME GJ CJ -, then G C A - per row entry (the 4th field blank)
        for k in range(4, len(f), 4):
            g, c, a = (f[k:k + 3] + ["", "", ""])[:3]
            if g == c == a == "":
                continue
            if g == "" or a == "":
                raise ValueTypeError(f"{where}: column {col} has an incomplete (G, C, A) entry")
            key = ((_int(g), _int(c)), col)
            if key in out:
                raise DomainError(f"{where}: entry {key} given twice")
            out[key] = _num(a, where)
    return _symmetric(out, where) if ifo == 6 else out


def _grids(cards):
    rows = []
    for name, f in cards:
        if name == "GRID":
            if f[1].strip() not in ("", "0"):
                raise DomainError(f"GRID {f[0]}: coordinate system {f[1]} (only the basic system, 0, is read)")
            rows.append([_int(f[0])] + [_num(x, f"GRID {f[0]}") for x in f[2:5]])
    return rows


def read_fe_dmig(path, *, mass, stiffness, attach, units, nodes=None, source=None):
    """FEData from the DMIG matrices ``mass`` and ``stiffness`` of a Nastran
    punch (or bulk data) file (module docstring); ``nodes`` defaults to the
    file's GRID cards."""
    where = source or f"DMIG {str(path)!r}"
    cards = _cards(path)
    Me = _dmig(cards, mass.upper(), path)
    Ke = _dmig(cards, stiffness.upper(), path)
    if nodes is None:
        nodes = _grids(cards)
        if not nodes:
            raise DomainError(f"{where}: no GRID cards: give the node table (nodes)")
    return _from_entries(Me, Ke, nodes, attach, units, where)
