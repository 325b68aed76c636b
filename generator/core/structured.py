"""The structured path: the right-hand side of a body with appendages from
per-type functions and a block-arrow elimination (issue 14 stage 2,
docs/structured.md).

A model whose components recorded their energies as instance terms
(:meth:`Model.add_instance`) splits into the *hub* (every speed that is not
an instance's own) and the instances.  Each instance ``k`` contributes, in
local symbols (its frame rates ``w``, coordinates ``eta``, speeds
``eta_dot``, time, per-instance arguments ``pi``):

* mass blocks ``M_ww``, ``M_we``, ``M_ee`` (``T`` is quadratic in
  ``(w, eta_dot)``);
* the Lagrange rows of ``eta``: ``f_e = dL/deta - d/dt|_a dT/deta_dot - dR/deta_dot``;
* its part of the body-rate rows, Euler-Poincare (Samin 1975 sec. 1):
  ``f_w = -w x H - d/dt|_a H - dR/dw`` with ``H = dT/dw``.

Its block is eliminated locally, ``X = M_ee^-1 [M_ew, f_e]`` (the unrolled
LDL^T of :mod:`generator.core.linalg`), leaving the Schur terms
``S_k = M_ww - M_we X_w`` and ``g_k = f_w - M_we X_f`` on the hub.  The hub
system ``(M0 + sum S_k) a_h = f0 + sum g_k`` (``M0``, ``f0``: the energies
outside the instances and the applied forces) is factored last, and
``a_e = X_f - X_w a_w`` gives each instance's accelerations.  A frame whose
rates are prescribed (no speeds) does not couple: its known ``w_dot``
enters ``f_e`` and the instance is solved on its own.

Instances whose per-type function is the same (byte-identical
serialization) share it: the rhs is an MX graph of one ``map`` call per
type around two small SX functions (gathering the instance arguments from
``(t, x, u, p)``, and the hub solve), so CasADi's code generator emits each
type once and loops over its instances.  :func:`plan` decides whether a
model takes this path (:data:`MIN_INSTANCES`) and says why not otherwise.

Energies that couple every instance through sums of their shares (a
:class:`~generator.core.declarations.Coupling`: the shifting mass centre of
Modi et al. 1983 eq. (5)) stay off the instances' blocks: an auxiliary
velocity and a gathered argument (:func:`_couple`, :mod:`.schur`).
"""
import dataclasses
from dataclasses import dataclass

import casadi as ca
import numpy as np

from . import schur
from .declarations import LocalForm

#: The structured path is taken by a model with at least this many instance
#: terms ...
MIN_INSTANCES = 2
#: ... and this many states.  Below it the straight-line code is a little
#: larger but up to 2x faster (bench/structured.py on hub + N beams, 2026-12-25
#: late: at 23 states 530 against 680 KB of C, rhs 0.93 against 0.62 us, dense
#: jac 7.1 against 3.6 us; at 55 states 0.58 against 2.4 MB, rhs 2.1 against
#: 3.9 us; docs/structured.md, "Which path").
MIN_STATES = 40
#: Relative tolerance of the check that a shared local form reproduces its
#: instance's energies (at one random point; values of order 1).
LOCAL_CHECK_TOL = 1e-9


@dataclass
class Instance:
    """An instance term placed in the model: its speed indices (in ``v``)
    and coordinate indices (in ``q``), its frame's angular velocity ``w``
    (linear in the speeds: ``w = E(q) v + w_0(q, t)``) and the part
    ``w_dot`` of its rate that does not depend on the accelerations
    (``dw/dt`` at ``v_dot = 0``), its :class:`LocalForm` and
    ``C``, the rotation from the local form's axes to the frame's
    (``LocalForm.C``, the identity when ``None``).  ``gathered``: the entries
    of ``pi`` that hold a coupling's gathered argument (:func:`_couple`)."""
    name: str
    speeds: list
    coords: list
    w: ca.SX
    wdot: ca.SX
    local: LocalForm
    C: ca.SX
    gathered: tuple = ()


@dataclass
class Type:
    """The instances that share one per-type function, and that function's
    equations (:class:`~generator.core.schur.Local`, from the local form of
    the first member; ``ne`` its number of coordinates)."""
    members: list
    equations: object

    @property
    def ne(self):
        return self.equations.ne


@dataclass
class Plan:
    """The block structure of a model on the structured path: ``hub`` the
    hub speed indices, ``types`` the per-type functions with their
    instances, and the energies outside the instances."""
    hub: list
    types: list
    rest: dict


def with_rates(m, pi, pi_value, T=None, groups=None):
    """``(pi, pi_value, pi_dot)`` for per-instance arguments ``pi`` valued
    ``pi_value``: a rate symbol is appended for every entry whose value
    varies in time or with the coordinates (a deploying length, a field such
    as the local vertical) and on which ``T`` depends (the kinetic energy in
    local symbols, with a coupling share: the time derivative of the
    momenta runs through it; every moving entry when None), valued ``d/dt``
    at zero accelerations, ``d pi_value/d(q, t) . (q_dot, 1)``; ``pi_dot``
    maps each entry to its rate (None when no entry needs one).  ``groups``:
    ``[(start, stop)]`` ranges of entries that are one argument (a vector
    such as a first moment): all or none of them get rates, so that an
    instance whose argument has a structurally zero entry shares the type of
    one whose entry moves."""
    along = ca.vertcat(m.q, m.t)
    groups = [(k, k + 1) for k in range(pi.numel())] if groups is None else groups
    moving = []
    for a, b in groups:
        idx = list(range(a, b))
        if any(ca.depends_on(pi_value[k], along) for k in idx) and \
                (T is None or any(ca.depends_on(T, pi[k]) for k in idx)):
            moving += idx
    if not moving:
        return pi, pi_value, None
    rates = ca.SX.sym("pi_rate", len(moving))
    dot = ca.SX.zeros(pi.numel())
    for j, k in enumerate(moving):
        dot[k] = rates[j]
    pi_dot = ca.vertcat(dot, ca.SX.zeros(len(moving)))
    qdot = ca.vertcat(m.qdot(), 1)
    values = ca.vertcat(*[ca.jtimes(pi_value[k], along, qdot) for k in moving])
    return ca.vertcat(pi, rates), ca.vertcat(pi_value, values), pi_dot


def plan(eq, min_states=None):
    """The :class:`Plan` of ``eq``'s model, or a string saying why it does
    not take the structured path (``min_states``: :data:`MIN_STATES` when
    None; 0 builds the plan of any model that has the structure)."""
    min_states = MIN_STATES if min_states is None else min_states
    cache = eq.__dict__.setdefault("_plan_cache", {})
    if min_states not in cache:
        cache[min_states] = _plan(eq, min_states)
    return cache[min_states]


def _plan(eq, min_states):
    m = eq.model
    rec = m.instances
    if rec is None:
        return "its energies were set directly after components recorded them"
    terms, rest = rec
    if len(terms) < MIN_INSTANCES:
        return f"it has {len(terms)} instance term(s), fewer than {MIN_INSTANCES}"
    if eq.nx < min_states:
        return f"it has {eq.nx} states, fewer than {min_states}"
    if eq.nc or m.drives:
        return "it has constraints or driven coordinates"
    if m.coupling is not None and ca.depends_on(ca.SX(m.coupling.mass), ca.vertcat(m.q, m.v)):
        return "its coupling's mass depends on the state"
    placed = []
    for term in terms:
        inst = _place(m, term)
        if isinstance(inst, str):
            return f"instance {term.name!r}: {inst}"
        placed.append(inst)
    own = sorted(i for inst in placed for i in inst.speeds)
    if len(set(own)) != len(own):
        return "two instances share a speed"
    v, q = m.v, m.q
    mine = ca.vertcat(*[v[i] for i in own], *[q[i] for inst in placed for i in inst.coords])
    if any(ca.depends_on(inst.w, mine) for inst in placed):
        return "a frame's angular velocity depends on an instance's coordinates or speeds"
    for inst, term in zip(placed, terms):
        own_pi = [inst.local.pi_value[k] for k in range(inst.local.pi.numel()) if k not in inst.gathered]
        if own_pi and ca.depends_on(ca.vertcat(*own_pi), mine):
            return f"instance {term.name!r}: an argument depends on an instance's coordinates or speeds"
        own_vars = set(inst.speeds), set(inst.coords)
        others = ca.vertcat(*[v[i] for i in own if i not in own_vars[0]],
                            *[q[i] for o in placed if o is not inst for i in o.coords])
        if ca.depends_on(ca.vertcat(term.T, term.V, term.R), others):
            return f"instance {term.name!r}: its energies depend on another instance's coordinates"
    for key in ("T", "V", "R"):
        if ca.depends_on(ca.SX(rest[key]), mine):
            return f"an energy outside the instances ({key}) depends on an instance's coordinates"
    hub = [i for i in range(v.numel()) if i not in set(own)]
    return Plan(hub, _types(m, placed), rest)


def _place(m, term):
    """An :class:`Instance` for ``term``, or why it cannot be one."""
    v, q = m.v, m.q
    vi = {v[i].name(): i for i in range(v.numel())}
    qi = {q[i].name(): i for i in range(q.numel())}
    kin = {vs.name(): qs.name() for qs, vs in m.lagrange_coordinates}
    speeds, coords = [], []
    for k in range(term.eta_dot.numel()):
        s = term.eta_dot[k]
        if not s.is_symbolic() or s.name() not in kin or kin[s.name()] != term.eta[k].name():
            return "its speeds are not the rates of its coordinates"
        speeds.append(vi[s.name()])
        coords.append(qi[term.eta[k].name()])
    w = term.w
    if ca.depends_on(ca.jacobian(w, v), v):
        return "its frame's angular velocity is not linear in the speeds"
    qdot = m.qdot()
    wdot = ca.jtimes(w, ca.vertcat(q, m.t), ca.vertcat(qdot, 1)) if q.numel() else ca.jacobian(w, m.t)
    allowed = ca.vertcat(term.eta, term.eta_dot, m.p, m.t, m.q, *ca.symvar(w))
    rest = [s for s in ca.symvar(ca.vertcat(term.T, term.V, term.R)) if not _member(s, allowed)]
    if rest:
        return f"its energies depend on {rest[0].name()!r}, neither its own nor its frame's"
    local = _checked_local(m, term, w)
    if local is None:
        return ("its frame's angular velocity is an expression of the coordinates or speeds and the "
                "component gives no local form that reproduces its energies")
    C = ca.SX.eye(3) if local.C is None else ca.SX(local.C)
    gathered = ()
    if term.z is not None:
        if m.coupling is None:
            return "it gave coupling shares but the model has no coupling"
        local, gathered = _couple(m, local, C)
    return Instance(term.name, speeds, coords, w, wdot, local, C, gathered)


def _couple(m, loc, C):
    """``(loc, gathered)``: the local form of a coupled instance with the
    coupling's position-level argument ``lambda = W Y`` (hub axes; ``Y`` the
    sum of every instance's share) as three more entries of ``pi``, valued
    ``C^T lambda`` and entering ``V`` as ``lambda . y``: its gradient is that
    of ``1/2 Y^T W Y`` in the instance's coordinates.  The velocity-level
    part, ``-|Z|^2/2 mass``, goes through the auxiliary velocity
    (:class:`~generator.core.schur.Local`, docs/structured.md)."""
    cp = m.coupling
    if ca.SX(cp.W).is_zero():                 # no position-level coupling
        return loc, ()
    lam = ca.SX.sym("lambda", 3)
    k0 = loc.pi.numel()
    pd = None if loc.pi_dot is None else ca.vertcat(loc.pi_dot, ca.SX.zeros(3))
    out = dataclasses.replace(loc, V=loc.V + ca.dot(lam, loc.y), pi=ca.vertcat(loc.pi, lam),
                              pi_value=ca.vertcat(loc.pi_value, ca.mtimes(C.T, ca.mtimes(cp.W, cp.Y))), pi_dot=pd)
    return out, tuple(range(k0, k0 + 3))


def _member(s, vec):
    return any(ca.is_equal(s, vec[k]) for k in range(vec.numel()))


def _substituted(m, term, w):
    """The instance's energies in local symbols by substitution (no sharing:
    its constants stay baked in), ``pi`` being the model's whole ``p`` and
    the hub coordinates the energies depend on (with their rates); or
    ``None`` when ``w`` depends on speeds but is not made of speed symbols
    (it cannot be replaced by a local symbol)."""
    ne = term.eta.numel()
    wl, eta, etad = ca.SX.sym("w", 3), ca.SX.sym("eta", ne), ca.SX.sym("eta_dot", ne)
    t, pi = ca.SX.sym("t"), ca.SX.sym("pi", m.p.numel())
    old, new = [term.eta, term.eta_dot, m.p, m.t], [eta, etad, pi, t]
    if ca.depends_on(w, ca.vertcat(m.q, m.v)):
        if not all(w[k].is_symbolic() for k in range(3)):
            return None
        old.append(w)
        new.append(wl)
    shares = [ca.SX.zeros(3) if a is None else a for a in (term.z, term.y)]
    T, V, R, z, y = ca.substitute([term.T, term.V, term.R] + shares, [ca.vertcat(*old)], [ca.vertcat(*new)])
    e = ca.vertcat(T, V, R, z, y)
    hub_q = [m.q[i] for i in range(m.q.numel()) if ca.depends_on(e, m.q[i])]   # a field of the hub's attitude
    pq = ca.SX.sym("pi_q", len(hub_q))
    if hub_q:
        T, V, R, z, y = ca.substitute([T, V, R, z, y], [ca.vertcat(*hub_q)], [pq])
    pi = ca.vertcat(pi, pq)
    pi, pi_value, pi_dot = with_rates(m, pi, ca.vertcat(m.p, *hub_q), ca.vertcat(T, z))
    z, y = (None, None) if term.z is None else (z, y)
    return LocalForm(T, V, R, wl, eta, etad, t, pi, pi_value, None, pi_dot, z, y)


def _checked_local(m, term, w):
    """The component's shared local form when it reproduces the instance's
    energies (one random point, :data:`LOCAL_CHECK_TOL`), else the
    substituted one."""
    if term.local is not None:
        try:
            loc = term.local()
        except Exception:       # a component argument that cannot be made symbolic
            loc = None
        if loc is not None and _agrees(m, term, w, loc):
            return loc
    return _substituted(m, term, w)


def _agrees(m, term, w, loc):
    """Whether ``loc`` gives the instance's energies and their partial time
    derivative (through ``t``, ``w`` and ``pi_dot``) at one random point."""
    ne = term.eta.numel()
    if loc.eta.numel() != ne or loc.pi.numel() != loc.pi_value.numel() or (loc.z is None) != (term.z is None):
        return False
    rates = set(loc.rates().values())
    if any(ca.depends_on(loc.pi_value[k], m.v) for k in range(loc.pi.numel()) if k not in rates):
        return False                 # an argument (not a rate) that depends on the speeds
    rng = np.random.default_rng(7)
    wl = w if loc.C is None else ca.mtimes(ca.SX(loc.C).T, w)
    e, moving = ca.vertcat(term.T, term.V, term.R), term.T
    if term.z is not None:             # the coupling shares, in the hub's axes
        e, moving = ca.vertcat(e, term.z, term.y), ca.vertcat(term.T, term.z)
    # d/dt at zero accelerations, along (q, t), of what the equations
    # differentiate in time (T, and z through u . z); the speeds are held
    along, qdot = ca.vertcat(m.q, m.t), ca.vertcat(m.qdot(), 1)
    glob = ca.Function("g", [m.x, m.p, m.t], [e, ca.jtimes(moving, along, qdot), wl, ca.jtimes(wl, along, qdot),
                                               loc.pi_value])
    x, p, t = rng.uniform(0.5, 1.0, m.x.numel()), np.array(m.param_vector()), 0.3
    e, edot, wv, wdot, piv = glob(x, p, t)
    vals = ca.Function("v", [m.x], [term.eta, term.eta_dot])(x)
    el, ml = ca.vertcat(loc.T, loc.V, loc.R), loc.T
    if loc.z is not None:               # C: numbers at this point (it may hold the parameters)
        Cl = ca.DM.eye(3) if loc.C is None else ca.Function("C", [m.p], [ca.SX(loc.C)])(p)
        el = ca.vertcat(el, ca.mtimes(Cl, loc.z), ca.mtimes(Cl, loc.y))
        ml = ca.vertcat(loc.T, ca.mtimes(Cl, loc.z))
    pd = ca.SX.zeros(loc.pi.numel()) if loc.pi_dot is None else ca.SX(loc.pi_dot)
    wd = ca.SX.sym("wd", 3)
    dl = ca.jtimes(ml, ca.vertcat(loc.w, loc.eta, loc.t, loc.pi), ca.vertcat(wd, loc.eta_dot, 1, pd))
    lf = ca.Function("l", [loc.w, loc.eta, loc.eta_dot, loc.t, loc.pi, wd], [el, dl])
    e2, edot2 = lf(wv, vals[0], vals[1], t, piv, wdot)
    ref = np.concatenate([np.array(e).ravel(), np.array(edot).ravel()])
    got = np.concatenate([np.array(e2).ravel(), np.array(edot2).ravel()])
    return bool(np.all(np.isfinite(got)) and np.max(np.abs(ref - got)) <= LOCAL_CHECK_TOL * max(1.0, np.max(np.abs(ref))))


def field_entries(m, members):
    """The entries of a type's ``pi`` that vary with the hub's coordinates in
    some member (a field such as the local vertical): the hub rows get
    ``(d pi_dot/d v_H)^T dL/dpi`` through them (:mod:`generator.core.schur`)."""
    loc = members[0].local
    skip = set(loc.rates().values()) | set(members[0].gathered)     # a gathered argument is no field
    return [k for k in range(loc.pi.numel()) if k not in skip
            and any(ca.depends_on(inst.local.pi_value[k], m.q) for inst in members)]


def _types(m, placed):
    """Group the instances by their local energies (equal serialization of
    ``(w, eta, eta_dot, t, pi) -> (T, V, R), pi_dot``, which every per-type
    function is derived from); each type's equations are derived once."""
    groups, index = [], {}
    for inst in placed:
        loc = inst.local
        pd = ca.SX.zeros(loc.pi.numel()) if loc.pi_dot is None else ca.SX(loc.pi_dot)
        shares = [] if loc.z is None else [loc.z, loc.y]
        key = ca.Function("energies", [loc.w, loc.eta, loc.eta_dot, loc.t, loc.pi],
                          [ca.vertcat(loc.T, loc.V, loc.R, *shares), pd]).serialize()
        if key not in index:
            index[key] = len(groups)
            groups.append([])
        groups[index[key]].append(inst)
    return [Type(g, schur.Local(g[0].local, field_entries(m, g))) for g in groups]
