"""FE model builders for tests and for users without an FE code
(docs/fe_body.md, "Builders"): straight uniform or tapered beams of
Euler-Bernoulli frame elements (two bending directions and torsion), flat
rectangular Kirchhoff plates (scikit-fem Bogner-Fox-Schmit elements with a
membrane), and :func:`fe_assemble` to join parts at shared node labels.
Each returns an :class:`~generator.components.fe_data.FEData` in SI units with its
element data, which goes through the same path as data read from a file
(write it with :func:`~generator.components.fe_data.write_fe_native`).
"""
import math

import numpy as np

from ..core.errors import DomainError
from . import fe_elements as fel
from .fe_data import BEAM_PROPS, FEData, default_length_power
from ..core import lazy

sps = lazy.module("scipy.sparse")


def _prop(value, name, x, where):
    """A beam property at the stations x in [0, 1]: a number, or a callable
    f(x) (tapered beam), checked finite and >= 0."""
    v = np.array([float(value(float(s))) for s in x]) if callable(value) else np.full(x.size, float(value))
    if not np.all(np.isfinite(v)) or np.any(v < 0):
        raise DomainError(f"{where}: {name} must be finite and >= 0 along the beam")
    return v


def fe_beam(L, elements, *, rhoA, EI_2, EI_3, EA=None, GJ=None, rhoJ=None, start=(0.0, 0.0, 0.0),
            direction=(1.0, 0.0, 0.0), ref=(0.0, 1.0, 0.0), first_label=1, labels=None, attach="start",
            name="beam"):
    """A straight beam of ``elements`` equal frame elements from ``start``
    along ``direction`` (length ``L``), local axis 2 toward ``ref``.
    Properties are numbers or callables of x = s/L in [0, 1] (tapered beams;
    each varies linearly inside an element): ``rhoA`` mass per length,
    ``EI_2`` and ``EI_3`` bending stiffnesses toward local 2 and 3, ``EA``
    (default 1e6 max(EI)/L^2: a practically inextensible beam), torsion
    ``GJ`` with ``rhoJ`` (both or neither: without them the nodes have no
    twist DOF).  Nodes are labelled ``first_label``, ... from the start (or
    ``labels``, one per node, to join other parts with :func:`fe_assemble`);
    ``attach="start"`` clamps all DOFs of the first node (``None``: no
    attachment)."""
    where = f"FE beam {name!r}"
    if not (isinstance(elements, int) and not isinstance(elements, bool) and elements >= 1):
        raise DomainError(f"{where}: elements must be an integer >= 1, got {elements!r}")
    if not (math.isfinite(float(L)) and float(L) > 0):
        raise DomainError(f"{where}: L must be > 0, got {L!r}")
    if (GJ is None) != (rhoJ is None):
        raise DomainError(f"{where}: torsion needs both GJ and rhoJ (or neither)")
    L = float(L)
    dvec = np.asarray(direction, float)
    dvec = dvec / math.sqrt(math.fsum(dvec * dvec))
    x = np.arange(elements + 1) / elements
    nodes = np.asarray(start, float)[None, :] + (L * x)[:, None] * dvec[None, :]
    vals = {}
    for key, val in (("rhoA", rhoA), ("EI_2", EI_2), ("EI_3", EI_3)):
        vals[key] = _prop(val, key, x, where)
        if np.any(vals[key] <= 0):
            raise DomainError(f"{where}: {key} must be > 0 along the beam")
    ea = EA if EA is not None else 1e6 * max(vals["EI_2"].max(), vals["EI_3"].max()) / L ** 2
    vals["EA"] = _prop(ea, "EA", x, where)
    vals["GJ"] = _prop(GJ or 0.0, "GJ", x, where)
    vals["rhoJ"] = _prop(rhoJ or 0.0, "rhoJ", x, where)
    props = np.zeros((elements, 2, len(BEAM_PROPS)))
    for k, key in enumerate(BEAM_PROPS):
        props[:, 0, k], props[:, 1, k] = vals[key][:-1], vals[key][1:]
    if labels is None:
        labels = first_label + np.arange(elements + 1)
    elif len(labels) != elements + 1:
        raise DomainError(f"{where}: labels needs {elements + 1} entries (one per node), got {len(labels)}")
    labels = np.asarray(labels, dtype=np.int64)
    comps = (1, 2, 3, 4, 5, 6) if GJ is not None else (1, 2, 3, 5, 6)
    if GJ is None and abs(abs(float(dvec @ np.array([1.0, 0, 0]))) - 1) > 1e-12:
        raise DomainError(f"{where}: a beam without torsion must lie along body axis 1")
    dofs = np.array([[n, c] for n in range(elements + 1) for c in comps], dtype=np.int64)
    enodes = np.column_stack([np.arange(elements), np.arange(1, elements + 1)])
    refs = np.tile(np.asarray(ref, float), (elements, 1))
    data = FEData(nodes, labels, dofs, sps.csr_matrix((len(dofs), len(dofs))), sps.csr_matrix((len(dofs),) * 2),
                  np.zeros(0, dtype=np.int64), default_length_power(dofs[:, 1]),
                  {"beam": {"nodes": enodes, "props": props, "ref": refs}}, None, where)
    data = assemble_elements(data)
    if attach == "start":
        data.attach = np.nonzero(dofs[:, 0] == 0)[0]
    elif attach is not None:
        raise DomainError(f"{where}: attach must be 'start' or None, got {attach!r}")
    return data.check(where)


def assemble_elements(data):
    """M and K of ``data`` assembled from its element data."""
    N = data.n_dofs
    M = sps.csr_matrix((N, N))
    K = sps.csr_matrix((N, N))
    if "beam" in data.elements:
        b = data.elements["beam"]
        en = np.asarray(b["nodes"])
        Me, Ke = fel.beam_matrices(data.nodes[en[:, 0]], data.nodes[en[:, 1]], np.asarray(b["ref"], float),
                                   np.asarray(b["props"], float))
        rows = fel.beam_rows(data, en)
        M, K = M + fel.scatter(Me, rows, N), K + fel.scatter(Ke, rows, N)
    if "plate" in data.elements:
        from . import fe_plate
        Mp, Kp = fe_plate.plate_matrices(data)
        M, K = M + Mp, K + Kp
    if "mass" in data.elements:
        M = M + _lumped(data)
    data.M, data.K = _symmetrize(M), _symmetrize(K)
    return data


def _symmetrize(A):
    """(A + A^T)/2: exactly symmetric (the element products leave last-bit
    asymmetry), so that one triangle stored in a file is the whole matrix."""
    A = sps.csr_matrix(A)
    return fel._sum_duplicates(((A + A.T) * 0.5).tocoo())


def element_load(data, b, c, cache=None):
    """Consistent load vector (N,) of the body force rho x_b e_c (b = 0: e_c)."""
    F = np.zeros(data.n_dofs)
    if "beam" in data.elements:
        bm = data.elements["beam"]
        en = np.asarray(bm["nodes"])
        Fe = fel.beam_load(data.nodes[en[:, 0]], data.nodes[en[:, 1]], np.asarray(bm["ref"], float),
                           np.asarray(bm["props"], float), b, c)
        F = F + fel.scatter_vec(Fe, fel.beam_rows(data, en), data.n_dofs)
    if "plate" in data.elements:
        from . import fe_plate
        F = F + fe_plate.plate_load(data, b, c, cache)
    if "mass" in data.elements:                    # point masses: m a(x_node)
        el = data.elements["mass"]
        for n, pr in zip(np.asarray(el["nodes"]).tolist(), np.asarray(el["props"], float)):
            a = 1.0 if b == 0 else data.nodes[n, b - 1]
            F[data.dof_index(int(data.node_ids[n]), c)] += pr[0] * a
    return F


def element_geometric(data, d, b, c, cache=None):
    """Geometric stiffness (N x N) of the stress of load case (b, c), whose
    static displacement is ``d`` (N,)."""
    N = data.n_dofs
    KG = sps.csr_matrix((N, N))
    if "beam" in data.elements:
        bm = data.elements["beam"]
        en = np.asarray(bm["nodes"])
        rows = fel.beam_rows(data, en)
        de = np.where(rows >= 0, d[np.maximum(rows, 0)], 0.0)
        Kg = fel.beam_geometric(data.nodes[en[:, 0]], data.nodes[en[:, 1]], np.asarray(bm["ref"], float),
                                np.asarray(bm["props"], float), de, b, c)
        KG = KG + fel.scatter(Kg, rows, N)
    if "plate" in data.elements:
        from . import fe_plate
        KG = KG + fe_plate.plate_geometric(data, d, b, c, cache)
    return _symmetrize(KG)


def _lumped(data):
    """Diagonal mass of the point masses: m on the translations, the
    principal inertias (J1, J2, J3 about the body axes) on the rotations."""
    el = data.elements["mass"]
    rows, vals = [], []
    for n, pr in zip(np.asarray(el["nodes"]).tolist(), np.asarray(el["props"], float)):
        lab = int(data.node_ids[n])
        for c in (1, 2, 3):
            rows.append(data.dof_index(lab, c))
            vals.append(pr[0])
        for c in (4, 5, 6):
            if pr[c - 3] != 0:
                rows.append(data.dof_index(lab, c))
                vals.append(pr[c - 3])
    N = data.n_dofs
    return sps.csr_matrix((vals, (rows, rows)), shape=(N, N))


def fe_point_mass(data, node_label, mass, inertia=(0.0, 0.0, 0.0)):
    """``data`` with a rigid point mass ``mass`` (and principal inertias
    ``inertia`` about the body axes) at node ``node_label``, e.g. an antenna
    dish at the tip of a boom: lumped on the node's DOFs, recorded as element
    data (its inertia load enters the geometric stiffness)."""
    where = f"point mass on {data.source!r}"
    if not (np.isfinite(mass) and mass > 0) or any(not (np.isfinite(j) and j >= 0) for j in inertia):
        raise DomainError(f"{where}: mass must be > 0 and the inertias >= 0")
    idx = np.nonzero(data.node_ids == node_label)[0]
    if not idx.size:
        raise DomainError(f"{where}: no node {node_label}")
    el = dict(data.elements)
    old = el.get("mass", {"nodes": np.zeros(0, dtype=np.int64), "props": np.zeros((0, 4))})
    el["mass"] = {"nodes": np.concatenate([old["nodes"], idx[:1]]),
                  "props": np.vstack([old["props"], [[float(mass)] + [float(j) for j in inertia]]])}
    out = FEData(data.nodes, data.node_ids, data.dofs, data.M, data.K, data.attach, data.length_power, el,
                 data.KG, data.source)
    return assemble_elements(out).check(where)


def fe_assemble(parts, attach, name="assembly"):
    """Join FE parts (each an FEData with element data) at shared node labels
    (same label = same node; positions must agree) into one body, with the
    attachment DOFs ``attach``: a list of (node label, component).  M and K
    are assembled again from the union of the element data."""
    where = f"FE assembly {name!r}"
    labels, pos = [], {}
    for p in parts:
        for lab, x in zip(p.node_ids.tolist(), p.nodes):
            if lab in pos:
                if not np.allclose(pos[lab], x, rtol=0, atol=1e-12 * max(1.0, float(np.abs(x).max()))):
                    raise DomainError(f"{where}: node {lab} has two different positions")
            else:
                pos[lab] = np.asarray(x, float)
                labels.append(lab)
    index = {lab: i for i, lab in enumerate(labels)}
    comps = {}
    for p in parts:
        for (n, c), lp in zip(p.dofs.tolist(), p.length_power.tolist()):
            comps.setdefault(int(p.node_ids[n]), {})[c] = lp
    dofs, lpow = [], []
    for lab in labels:
        for c in sorted(comps.get(lab, {})):
            dofs.append((index[lab], c))
            lpow.append(comps[lab][c])
    dofs = np.array(dofs, dtype=np.int64)
    elements = {}
    for p in parts:
        for kind, el in p.elements.items():
            remap = np.vectorize(lambda i, p=p: index[int(p.node_ids[i])])(np.asarray(el["nodes"]))
            cur = elements.setdefault(kind, {k: [] for k in el})
            for k, v in el.items():
                cur[k].append(remap if k == "nodes" else np.asarray(v))
    elements = {kind: {k: np.concatenate(v) for k, v in el.items()} for kind, el in elements.items()}
    N = len(dofs)
    data = FEData(np.array([pos[lab] for lab in labels]), np.array(labels, dtype=np.int64), dofs,
                  sps.csr_matrix((N, N)), sps.csr_matrix((N, N)), np.zeros(0, dtype=np.int64),
                  np.array(lpow, float), elements, None, where)
    data = assemble_elements(data)
    data.attach = np.array([data.dof_index(a, c) for a, c in attach], dtype=np.int64)
    return data.check(where)
