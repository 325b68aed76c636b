"""Finite-element data of a flexible body and its native file format
(docs/fe_body.md, "Data" and "The native format").

:class:`FEData` is what every reader and builder produces and what
:func:`generator.components.fe_body.add_fe_body` reduces: node positions in
the body's axes, the DOF table (node, component), the mass and stiffness
matrices over those DOFs, the DOFs that attach the body to its parent, and
optionally element data (for the geometric stiffness of centrifugal
stiffening) or geometric-stiffness matrices of the twelve unit inertia
loads.  Everything is held in SI units; readers convert on the way in.

DOF components follow Nastran: 1, 2, 3 translations along the body axes, 4,
5, 6 small rotations about them, 0 a scalar (generalized) DOF that takes no
part in rigid motion (e.g. the twist w_xy of a Bogner-Fox-Schmit plate).
Each DOF has a *length power* p (1 for translations, 0 for rotations, given
for scalars): M_ij is in kg m^(2 - p_i - p_j), K_ij in kg m^(2 - p_i - p_j)/s^2.

Native format (``.npz``, ``format = "flexgen-fe"``, ``version = 1``):
named arrays, the units declared by the file in ``units`` = [length, mass,
time] (names in :data:`LENGTH`, :data:`MASS`, :data:`TIME`):

=====================  ==========  ====================================================
array                  shape       meaning
=====================  ==========  ====================================================
format, version        ()          "flexgen-fe", 1
units                  (3,)        length, mass and time unit names
node_ids, nodes        (n,), (n,3) node labels and positions (body axes)
dofs                   (N, 2)      (node label, component 0..6) of each matrix row
dof_length_power       (N,)        optional; required where a component is 0
M_i, M_j, M_v          (nnz,)      mass matrix triplets (both triangles, or one:
                                   ``M_sym = "lower"|"upper"`` mirrors it)
K_i, K_j, K_v          (nnz,)      stiffness matrix triplets (same rule, ``K_sym``)
attach                 (k, 2)      (node label, component) of the attachment DOFs
beam_nodes             (E, 2)      optional element data: beam elements (node labels)
beam_props             (E, 2, 6)   rhoA, EA, EI_2, EI_3, GJ, rhoJ at both element ends
beam_ref               (E, 3)      a vector in the element's local 1-2 plane
plate_nodes            (E, 4)      optional: rectangular plate elements (counter-clockwise,
                                   axis-aligned, in a plane z = const of the body axes)
plate_props            (E, 4)      thickness h, Young's modulus E, Poisson nu, density rho
mass_nodes, mass_props (E,), (E,4) optional: point masses m, J1, J2, J3 (lumped, body axes)
KG<b><c>_i/_j/_v       (nnz,)      optional: geometric stiffness of the stress of the body force
                                   rho a, a = x_b e_c / s^2 (b = 0: a = e_c m/s^2), c = 1..3
=====================  ==========  ====================================================
"""
from dataclasses import dataclass, field, replace
import os

import numpy as np

from ..core.errors import DomainError, ValueTypeError
from ..core import lazy

sps = lazy.module("scipy.sparse")

FORMAT, VERSION = "flexgen-fe", 1

#: unit name -> factor to SI
LENGTH = {"m": 1.0, "mm": 1e-3, "cm": 1e-2, "km": 1e3, "in": 0.0254, "ft": 0.3048}
MASS = {"kg": 1.0, "g": 1e-3, "t": 1e3, "tonne": 1e3, "lbm": 0.45359237, "slug": 14.5939029372,
        "slinch": 175.126835246, "lbf*s^2/in": 175.126835246}
TIME = {"s": 1.0, "ms": 1e-3}

#: the twelve unit inertia loads rho x_b e_c: (b, c), b = 0 uniform
LOAD_CASES = tuple((b, c) for b in range(4) for c in range(1, 4))
BEAM_PROPS = ("rhoA", "EA", "EI_2", "EI_3", "GJ", "rhoJ")
#: length and mass powers of each beam property (for unit conversion), and time power
_BEAM_DIM = {"rhoA": (-1, 1, 0), "EA": (1, 1, -2), "EI_2": (3, 1, -2), "EI_3": (3, 1, -2),
             "GJ": (3, 1, -2), "rhoJ": (1, 1, 0)}
_PLATE_DIM = ((1, 0, 0), (-1, 1, -2), (0, 0, 0), (-3, 1, 0))      # h, E, nu, rho


def unit_factors(units, where):
    """(length, mass, time) factors to SI of ``units`` = [length, mass, time]
    names (or "SI")."""
    if isinstance(units, str):
        if units.upper() == "SI":
            return 1.0, 1.0, 1.0
        units = units.replace("-", " ").replace(",", " ").split()
    try:
        lu, mu, tu = (str(u) for u in units)
    except (TypeError, ValueError):
        raise ValueTypeError(f"{where}: units must be [length, mass, time] names or 'SI', "
                             f"got {units!r}") from None
    out = []
    for name, table, what in ((lu, LENGTH, "length"), (mu, MASS, "mass"), (tu, TIME, "time")):
        if name not in table:
            raise DomainError(f"{where}: unknown {what} unit {name!r} (known: {', '.join(table)})")
        out.append(table[name])
    return tuple(out)


@dataclass
class FEData:
    """A finite-element body in SI units (module docstring).  ``dofs[r] =
    (node index, component)`` (node *index* into ``nodes``, not label);
    ``attach``: row indices of the attachment DOFs; ``elements``: optional
    ``{"beam": {...}, "plate": {...}}`` element data; ``KG``: optional
    {(b, c): N x N geometric stiffness of the unit load rho x_b e_c}."""
    nodes: np.ndarray
    node_ids: np.ndarray
    dofs: np.ndarray
    M: "sps.csr_matrix"
    K: "sps.csr_matrix"
    attach: np.ndarray
    length_power: np.ndarray = None
    elements: dict = field(default_factory=dict)
    KG: dict = None
    source: str = ""

    @property
    def n_dofs(self):
        return int(self.dofs.shape[0])

    def _unit(self, c):
        return (self.dofs[:, 1] == c).astype(float)

    @property
    def mass(self):
        """Total mass: t^T M t for a unit translation t along axis 1."""
        t = self._unit(1)
        return float(t @ (self.M @ t))

    @property
    def first_moment(self):
        """int x dm of the undeformed body about the FE origin (FE axes),
        from the unit translation and rotation fields (exact for any element
        that represents rigid motion)."""
        from .fe_reduce import nodal_fields
        Pt, PR, _ = nodal_fields(self, np.zeros((self.n_dofs, 0)))
        A = Pt.T @ (self.M @ PR)                      # -skew(c)
        return -np.array([A[2, 1], A[0, 2], A[1, 0]])

    def check(self, where=None):
        """Validate shapes, finiteness, symmetry and definiteness hints; raise
        naming the offending array."""
        where = where or f"FE data {self.source or ''}".strip()
        n, N = self.nodes.shape[0], self.dofs.shape[0]
        if self.nodes.ndim != 2 or self.nodes.shape[1] != 3 or not np.all(np.isfinite(self.nodes)):
            raise DomainError(f"{where}: 'nodes' must be a finite (n, 3) array, got shape {self.nodes.shape}")
        if len(set(self.node_ids.tolist())) != n:
            raise DomainError(f"{where}: node labels are not unique")
        if self.dofs.ndim != 2 or self.dofs.shape[1] != 2 or N == 0:
            raise DomainError(f"{where}: 'dofs' must be an (N, 2) table, got shape {self.dofs.shape}")
        if np.any(self.dofs[:, 0] < 0) or np.any(self.dofs[:, 0] >= n):
            raise DomainError(f"{where}: a DOF refers to a node that is not in the node table")
        if np.any(self.dofs[:, 1] < 0) or np.any(self.dofs[:, 1] > 6):
            raise DomainError(f"{where}: DOF components must be 0..6")
        keys = [tuple(r) for r in self.dofs.tolist()]
        if len(set(keys)) != N:
            dup = next(k for k in keys if keys.count(k) > 1)
            raise DomainError(f"{where}: DOF (node {self.node_ids[dup[0]]}, component {dup[1]}) appears twice")
        for name in ("M", "K"):
            A = getattr(self, name)
            if A.shape != (N, N):
                raise DomainError(f"{where}: {name} is {A.shape[0]} x {A.shape[1]}, the DOF table has {N} rows")
            if not np.all(np.isfinite(A.data)):
                raise DomainError(f"{where}: {name} has non-finite entries")
            asym = abs(A - A.T).max() if A.nnz else 0.0
            if asym > 1e-9 * max(abs(A).max(), 1e-300):
                raise DomainError(f"{where}: {name} is not symmetric (max |{name} - {name}^T| = {asym:.3g})")
        d = self.M.diagonal()
        bad = np.nonzero(d < 0)[0]
        if bad.size:
            r = bad[0]
            raise DomainError(f"{where}: M has a negative diagonal entry at DOF (node "
                              f"{self.node_ids[self.dofs[r, 0]]}, component {self.dofs[r, 1]})")
        if self.length_power is None or np.any(~np.isfinite(self.length_power)):
            raise DomainError(f"{where}: scalar DOFs (component 0) need a length power")
        if np.any(self.attach < 0) or np.any(self.attach >= N):
            raise DomainError(f"{where}: attachment DOF out of range")
        return self

    def dof_index(self, node_label, component):
        """Row of the DOF (node label, component); DomainError if absent."""
        idx = np.nonzero(self.node_ids == node_label)[0]
        if not idx.size:
            raise DomainError(f"FE data {self.source!r}: no node {node_label}")
        rows = np.nonzero((self.dofs[:, 0] == idx[0]) & (self.dofs[:, 1] == component))[0]
        if not rows.size:
            raise DomainError(f"FE data {self.source!r}: node {node_label} has no component {component}")
        return int(rows[0])


def default_length_power(components):
    """1 for translations, 0 for rotations, NaN for scalar DOFs (to be given)."""
    c = np.asarray(components)
    return np.where((c >= 1) & (c <= 3), 1.0, np.where(c >= 4, 0.0, np.nan))


def convert(data, factors):
    """``data`` (in the units of ``factors`` = (length, mass, time) to SI)
    converted to SI: node positions, M, K, element properties, KG."""
    lf, mf, tf = factors
    if (lf, mf, tf) == (1.0, 1.0, 1.0):
        return data
    p = data.length_power
    s = lf ** (1.0 - p)                          # DOF scale: M_ij -> M_ij mf lf^(2 - p_i - p_j)
    D = sps.diags(s)
    M = (D @ data.M @ D * mf).tocsr()
    K = (D @ data.K @ D * (mf / tf ** 2)).tocsr()
    # KG of the acceleration field x_b e_c / s^2 (b = 0: e_c m/s^2): the matrix scales as K, the
    # field as lf tf^2 (b > 0) or tf^2 / lf (b = 0) per file unit: net mf lf^(+-1) (docs/fe_body.md)
    KG = None if data.KG is None else {(b, c): (D @ A @ D * (mf * (lf if b else 1.0 / lf))).tocsr()
                                       for (b, c), A in data.KG.items()}
    el = {}
    if "beam" in data.elements:
        b = dict(data.elements["beam"])
        props = np.array(b["props"], float)
        for j, name in enumerate(BEAM_PROPS):
            a, mm, t = _BEAM_DIM[name]
            props[:, :, j] *= lf ** a * mf ** mm * tf ** t
        b["props"] = props
        el["beam"] = b
    if "plate" in data.elements:
        pl = dict(data.elements["plate"])
        props = np.array(pl["props"], float)
        for j, (a, mm, t) in enumerate(_PLATE_DIM):
            props[:, j] *= lf ** a * mf ** mm * tf ** t
        pl["props"] = props
        el["plate"] = pl
    if "mass" in data.elements:
        ms = dict(data.elements["mass"])
        props = np.array(ms["props"], float)
        props[:, 0] *= mf
        props[:, 1:] *= mf * lf ** 2
        ms["props"] = props
        el["mass"] = ms
    return replace(data, nodes=data.nodes * lf, M=M, K=K, KG=KG, elements=el)


def from_tables(node_ids, nodes, dofs_by_label, M, K, attach_by_label, *, units="SI", length_power=None,
                elements=None, KG=None, source=""):
    """An :class:`FEData` from node labels and positions, the DOF table by
    node *label* and matrices in ``units``; converted to SI and checked."""
    where = f"FE data {source!r}" if source else "FE data"
    node_ids = np.asarray(node_ids, dtype=np.int64)
    nodes = np.asarray(nodes, dtype=float).reshape(-1, 3)
    lookup = {int(k): i for i, k in enumerate(node_ids.tolist())}
    dl = np.asarray(dofs_by_label, dtype=np.int64).reshape(-1, 2)
    try:
        dofs = np.array([[lookup[int(a)], int(c)] for a, c in dl.tolist()], dtype=np.int64).reshape(-1, 2)
    except KeyError as exc:
        raise DomainError(f"{where}: DOF table names node {exc.args[0]}, which is not in the node table") from None
    row = {(int(a), int(c)): r for r, (a, c) in enumerate(dl.tolist())}
    att = []
    for a, c in np.asarray(attach_by_label, dtype=np.int64).reshape(-1, 2).tolist():
        if (a, c) not in row:
            raise DomainError(f"{where}: attachment DOF (node {a}, component {c}) is not in the DOF table")
        att.append(row[(a, c)])
    lp = default_length_power(dofs[:, 1]) if length_power is None else np.asarray(length_power, float)
    # canonical DOF order: by node (node-table order), then component; every reader gives the same rows
    perm = np.lexsort((dofs[:, 1], dofs[:, 0]))
    inv = np.empty_like(perm)
    inv[perm] = np.arange(perm.size)
    M, K = sps.csr_matrix(M), sps.csr_matrix(K)
    if M.shape != (len(dofs), len(dofs)) or K.shape != (len(dofs), len(dofs)):
        raise DomainError(f"{where}: M is {M.shape[0]} x {M.shape[1]} and K {K.shape[0]} x {K.shape[1]}, "
                          f"the DOF table has {len(dofs)} rows")
    M, K = M[perm][:, perm].tocsr(), K[perm][:, perm].tocsr()
    KG = None if KG is None else {k: sps.csr_matrix(A)[perm][:, perm].tocsr() for k, A in KG.items()}
    data = FEData(nodes, node_ids, dofs[perm], M, K, np.sort(inv[np.array(att, dtype=np.int64)]),
                  lp[perm], dict(elements or {}), KG, source)
    data.check(where)           # shapes before conversion
    return convert(data, unit_factors(units, where)).check(where)


# ---------------------------------------------------------------------------
# native NPZ
def _triplets(prefix, A, out):
    A = sps.coo_matrix(A)
    order = np.lexsort((A.col, A.row))
    out[prefix + "_i"] = A.row[order].astype(np.int64)
    out[prefix + "_j"] = A.col[order].astype(np.int64)
    out[prefix + "_v"] = A.data[order].astype(float)


def write_fe_native(data, path, units=("m", "kg", "s")):
    """Write ``data`` as a native ``.npz`` file; ``units`` declares the
    units its numbers are in (SI unless the data were made in others, e.g.
    a builder fed with mm, t, s).  Returns the path."""
    unit_factors(units, f"FE file {str(path)!r}")
    out = {"format": np.array(FORMAT), "version": np.array(VERSION), "units": np.array(list(units)),
           "node_ids": data.node_ids, "nodes": data.nodes,
           "dofs": np.column_stack([data.node_ids[data.dofs[:, 0]], data.dofs[:, 1]]),
           "dof_length_power": data.length_power,
           "attach": np.column_stack([data.node_ids[data.dofs[data.attach, 0]], data.dofs[data.attach, 1]])
           if data.attach.size else np.zeros((0, 2), dtype=np.int64)}
    _triplets("M", data.M, out)
    _triplets("K", data.K, out)
    if "beam" in data.elements:
        b = data.elements["beam"]
        out["beam_nodes"] = data.node_ids[np.asarray(b["nodes"])]
        out["beam_props"] = np.asarray(b["props"], float)
        out["beam_ref"] = np.asarray(b["ref"], float)
    if "plate" in data.elements:
        p = data.elements["plate"]
        out["plate_nodes"] = data.node_ids[np.asarray(p["nodes"])]
        out["plate_props"] = np.asarray(p["props"], float)
    if "mass" in data.elements:
        ms = data.elements["mass"]
        out["mass_nodes"] = data.node_ids[np.asarray(ms["nodes"])]
        out["mass_props"] = np.asarray(ms["props"], float)
    for (b, c), A in (data.KG or {}).items():
        _triplets(f"KG{b}{c}", A, out)
    with open(path, "wb") as fh:
        np.savez(fh, **out)
    return path


def _matrix(z, prefix, N, where):
    try:
        i, j, v = (np.asarray(z[prefix + s]) for s in ("_i", "_j", "_v"))
    except KeyError:
        raise ValueTypeError(f"{where}: the matrix {prefix} needs the arrays {prefix}_i, {prefix}_j, {prefix}_v") \
            from None
    if not (i.shape == j.shape == v.shape) or i.ndim != 1:
        raise DomainError(f"{where}: {prefix}_i, {prefix}_j, {prefix}_v must be 1-D and of equal length")
    if i.size and (i.min() < 0 or j.min() < 0 or i.max() >= N or j.max() >= N):
        raise DomainError(f"{where}: {prefix} has an index outside the {N} DOFs")
    A = sps.coo_matrix((v.astype(float), (i, j)), shape=(N, N)).tocsr()
    sym = str(z[prefix + "_sym"]) if prefix + "_sym" in z else "full"
    if sym in ("lower", "upper"):
        A = (A + A.T - sps.diags(A.diagonal())).tocsr()
    elif sym != "full":
        raise DomainError(f"{where}: {prefix}_sym must be 'full', 'lower' or 'upper', got {sym!r}")
    return A


def read_fe_native(path):
    """Read a native ``.npz`` FE file (module docstring) into SI
    :class:`FEData`; errors name the file and the array."""
    where = f"FE file {str(path)!r}"
    if not os.path.isfile(path):
        raise DomainError(f"{where} does not exist")
    try:
        z = dict(np.load(path, allow_pickle=False))
    except (OSError, ValueError) as exc:
        raise ValueTypeError(f"{where} is not a readable .npz file ({exc})") from None
    if str(z.get("format", "")) != FORMAT:
        raise ValueTypeError(f"{where}: 'format' must be {FORMAT!r}")
    version = int(z.get("version", -1))
    if version != VERSION:
        raise ValueTypeError(f"{where}: version {version} is not supported (this flexgen reads {VERSION})")
    for k in ("units", "node_ids", "nodes", "dofs", "attach"):
        if k not in z:
            raise ValueTypeError(f"{where}: missing array {k!r}")
    N = int(np.asarray(z["dofs"]).reshape(-1, 2).shape[0])
    M, K = _matrix(z, "M", N, where), _matrix(z, "K", N, where)
    ids = np.asarray(z["node_ids"], dtype=np.int64)
    lookup = {int(k): i for i, k in enumerate(ids.tolist())}

    def idx(labels, what):
        try:
            return np.array([[lookup[int(a)] for a in r] for r in np.asarray(labels).tolist()], dtype=np.int64)
        except KeyError as exc:
            raise DomainError(f"{where}: {what} names node {exc.args[0]}, not in the node table") from None
    elements = {}
    if "beam_nodes" in z:
        elements["beam"] = {"nodes": idx(z["beam_nodes"], "beam_nodes"),
                            "props": np.asarray(z["beam_props"], float), "ref": np.asarray(z["beam_ref"], float)}
        if elements["beam"]["props"].shape != (len(elements["beam"]["nodes"]), 2, len(BEAM_PROPS)):
            raise DomainError(f"{where}: beam_props must have shape (E, 2, {len(BEAM_PROPS)})")
    if "plate_nodes" in z:
        elements["plate"] = {"nodes": idx(z["plate_nodes"], "plate_nodes"),
                             "props": np.asarray(z["plate_props"], float)}
        if elements["plate"]["props"].shape != (len(elements["plate"]["nodes"]), 4):
            raise DomainError(f"{where}: plate_props must have shape (E, 4)")
    if "mass_nodes" in z:
        elements["mass"] = {"nodes": idx(np.asarray(z["mass_nodes"]).reshape(-1, 1), "mass_nodes")[:, 0],
                            "props": np.asarray(z["mass_props"], float).reshape(-1, 4)}
    KG = {bc: _matrix(z, f"KG{bc[0]}{bc[1]}", N, where) for bc in LOAD_CASES if f"KG{bc[0]}{bc[1]}_i" in z}
    if KG and len(KG) != len(LOAD_CASES):
        raise DomainError(f"{where}: geometric stiffness needs all 12 load cases KG<b><c>, got {len(KG)}")
    lp = z.get("dof_length_power")
    return from_tables(ids, z["nodes"], z["dofs"], M, K, z["attach"], units=list(np.asarray(z["units"]).tolist()),
                       length_power=lp, elements=elements, KG=KG or None, source=str(path))
