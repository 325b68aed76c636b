"""The structured rhs (generator.core.structured, issue 14 stage 2) against
the engine's straight-line ODE on the same model.

The two are the same equations solved in a different order (per-instance
blocks eliminated onto the hub, against one minimum-degree LDL^T of the
whole M), so they agree to round-off: the tolerance, 1e-12 relative to
max(1, |xdot|), is ~1e3 times the measured differences (2e-17 to 1e-14)
and far below any modelling error (a wrong Euler-Poincare or w_dot term
gives differences of order 1).  Pivot scales are |diag M| in both."""
import dataclasses
import functools
import os
import sys

import casadi as ca
import numpy as np
import pytest

import generator
from generator import Frame, GravityGradient, Section, add_beam, add_rigid_body
from generator.core import derivatives, schur, structured

sys.path.insert(0, os.path.join(os.path.dirname(__file__), ".."))
import structured_models as sm  # noqa: E402

TOL = 1e-12


def _engine(eq):
    return ca.Function("engine", [eq.t, eq.x, eq.u, eq.p], [eq.xdot, _scales(eq), eq.pivots])


def _scales(eq):
    """The pivot scales the structured rhs must give: |diag M|, or with a
    mass-centre coupling those of the matrix it factors, M augmented by the
    auxiliary velocity u: its diagonal is diag(M + G^T G/mass) on the speeds
    (G = dZ/dv, the -|Z|^2/2 mass term taken back out) and mass on u's
    three (docs/structured.md)."""
    cp = eq.model.coupling
    if cp is None:
        return derivatives.pivot_scales(eq)
    G = ca.jacobian(cp.Z, eq.model.v)
    d = ca.diag(ca.densify(eq.M)) + ca.sum1(G * G).T / cp.mass
    return ca.vertcat(ca.fabs(d), ca.fabs(cp.mass) * ca.DM.ones(3))


def _rel(a, b):
    a, b = np.array(a).ravel(), np.array(b).ravel()
    if not b.size:
        return 0.0 if not a.size else np.inf
    return float(np.max(np.abs(a - b)) / max(1.0, np.max(np.abs(b))))


BUILDS = pytest.mark.parametrize("build", [sm.hub_beams, sm.forced_beams, sm.gimbal_beams, sm.spun_beams,
                                           sm.deploying_beams, sm.field_beams, sm.libration_beams, sm.shifted_beams,
                                           sm.coupled_beams],
                                 ids=["attitude-rates", "modal-forces", "lagrange-angles", "prescribed-spin",
                                      "deploying", "field", "libration-deploying-field", "mass-centre",
                                      "libration-mass-centre-field"])


def _structured(m):
    """The structured functions of ``m`` whatever its size (plan with no
    state threshold), and the model's equations."""
    eq = m.equations()
    pl = structured.plan(eq, min_states=0)
    assert not isinstance(pl, str), pl
    return schur.functions(eq, pl, "s_"), eq


def _points(m, eq, n=3):
    rng = np.random.default_rng(3)
    p = np.array(m.param_vector()) * rng.uniform(0.9, 1.1, eq.p.numel())
    for seed in range(n):
        yield rng.uniform(0, 5), sm.random_state(m, seed), rng.standard_normal(eq.u.numel()), p, rng


@BUILDS
def test_structured_rhs_equals_the_engine(build):
    m = build()
    F, eq = _structured(m)
    E = _engine(eq)
    for t, x, u, p, _ in _points(m, eq, 4):
        xdot, piv, scale = F["rhs"](t, x, u, p)
        ref, ref_scale, ref_piv = E(t, x, u, p)
        assert _rel(xdot, ref) < TOL
        assert _rel(scale, ref_scale) < TOL
        # Sylvester's law of inertia: any LDL^T of M has as many negative
        # pivots as M has negative eigenvalues, whatever the order (M can be
        # indefinite at these large random deformations: T is of second order)
        assert np.sum(np.array(piv) < 0) == np.sum(np.array(ref_piv) < 0)


@BUILDS
def test_structured_derivatives_equal_the_engine(build):
    """jvp, vjp and the dense jac (implicit differentiation of the block
    system, per-type local derivatives) against the engine's
    derivatives.jvp / vjp and Equations.jacobian, same tolerance."""
    m = build()
    F, eq = _structured(m)
    dx, du, dp = (ca.SX.sym(n, w.numel()) for n, w in (("dx", eq.x), ("du", eq.u), ("dp", eq.p)))
    xb = ca.SX.sym("xb", eq.nx)
    std = [eq.t, eq.x, eq.u, eq.p]
    jvp = ca.Function("jvp", std + [dx, du, dp], [derivatives.jvp(eq, dx, du, dp)])
    vjp = ca.Function("vjp", std + [xb], list(derivatives.vjp(eq, xb)))
    jac = ca.Function("engine_jac", std, [eq.jacobian(w) for w in (eq.x, eq.u, eq.p)])
    for t, x, u, p, rng in _points(m, eq):
        x = 0.3 * x if m.name != "hub_beams" else x           # keep the gimbal away from M's indefinite region
        d = [rng.standard_normal(n) for n in (eq.nx, eq.u.numel(), eq.p.numel())]
        assert _rel(F["jvp"](t, x, u, p, *d)[1], jvp(t, x, u, p, *d)) < TOL
        bar = rng.standard_normal(eq.nx)
        for a, b in zip(F["vjp"](t, x, u, p, bar)[:3], vjp(t, x, u, p, bar)):
            assert _rel(a, b) < TOL
        for a, b in zip(F["jac"](t, x, u, p)[:3], jac(t, x, u, p)):
            assert _rel(a, b) < TOL


@BUILDS
def test_staged_jac_and_vjp_equal_the_one_stage(build):
    """The code generator's staged jac and vjp (``schur.functions``'s
    ``split``, ``schur.STAGES``): at the earlier stages' outputs
    (``fw = forward(t, x, u, p)``, ``fl = jac_local(t, x, u, p, fw)``) they
    give the one-stage values bit for bit (the same SX functions on the same
    inputs, the stage outputs only copied); a stage's input has the pattern
    of the output it takes (C passes only structural non-zeros); and no
    stage calls a function of an earlier one, so each is emitted once: the
    forward pass shares the rhs's functions (the base unit), the per-type
    local Jacobians are the jac_local unit's."""
    m = build()
    eq = m.equations()
    split = {}
    F = schur.functions(eq, structured.plan(eq, min_states=0), "s_", split=split)
    assert set(split) == set(schur.STAGES) | {"forward"}
    calls = {k: {f.name() for f in split[k].find_functions()} for k in split}
    assert calls["forward"] == {f.name() for f in F["rhs"].find_functions()}
    for k, earlier in schur.STAGES.items():
        for e in earlier:
            assert not calls[e] & calls[k], (k, e)
            name = schur.STAGE_OUTPUT[e]
            assert split[k].sparsity_in(name) == split[e].sparsity_out(0), (k, name)
    assert any("type_jac" in n for n in calls["jac_local"]) and not any("type_jac" in n for n in calls["jac"])
    for t, x, u, p, rng in _points(m, eq, 2):
        fw = split["forward"](t, x, u, p)
        fl = split["jac_local"](t, x, u, p, fw)
        bar = rng.standard_normal(eq.nx)
        for k, seeds, stages in (("jac", [], [fw, fl]), ("vjp", [bar], [fw])):
            for a, b in zip(split[k](t, x, u, p, *seeds, *stages), F[k](t, x, u, p, *seeds)):
                assert np.array_equal(np.array(a), np.array(b)), k


@BUILDS
def test_structured_evaluations_equal_the_engine(build):
    """mass_matrix (and its pivots' inertia), forcing, energy [T, V, T + V,
    Jacobi] and, for the single-attitude hub, the inertial momentum."""
    m = build()
    F, eq = _structured(m)
    E = ca.vertcat(eq.T, eq.V, eq.T + eq.V, eq.jacobi)
    t3 = [eq.t, eq.x, eq.p]
    ref = {"mass_matrix": ca.Function("g_M", t3, [ca.densify(eq.M), eq.pivots]),
           "forcing": ca.Function("g_f", [eq.t, eq.x, eq.u, eq.p], [eq.f]),
           "energy": ca.Function("g_e", t3, [E]), "momentum": ca.Function("g_h", t3, [eq.h_inertial])}
    assert ("momentum" in F) == (build in (sm.hub_beams, sm.forced_beams, sm.deploying_beams, sm.field_beams,
                                           sm.shifted_beams))
    for t, x, u, p, _ in _points(m, eq):
        M, piv, _ = F["mass_matrix"](t, x, p)
        M_ref, piv_ref = ref["mass_matrix"](t, x, p)
        assert _rel(M, M_ref) < TOL
        assert np.sum(np.array(piv) < 0) == np.sum(np.array(piv_ref) < 0)
        assert _rel(F["forcing"](t, x, u, p), ref["forcing"](t, x, u, p)) < TOL
        assert _rel(F["energy"](t, x, p), ref["energy"](t, x, p)) < TOL
        if "momentum" in F:
            assert _rel(F["momentum"](t, x, p), ref["momentum"](t, x, p)) < TOL


def test_model_functions_take_the_structured_path():
    """hub_beams (43 states, 5 instances) takes the path for rhs, jac, jvp,
    vjp, mass_matrix, forcing, energy and momentum, with a dense Jacobian
    layout; outputs and the operating point stay straight-line."""
    m = sm.hub_beams()
    F = m.functions()
    assert {k for k, f in F.items() if f.is_a("MXFunction")} == {"rhs", "jac", "jvp", "vjp", "mass_matrix",
                                                                 "forcing", "energy", "momentum"}
    assert F["jac"].sparsity_out(0).is_dense()


def test_identical_instances_share_one_function():
    """hub_beams: b1, b2, b3 differ in root, axes and stiffness (per-instance
    arguments) and share one type; b4 (1 mode) and the plate are two more."""
    pl = structured.plan(sm.hub_beams().equations())
    assert [[i.name for i in ty.members] for ty in pl.types] == [["b1", "b2", "b3"], ["b4"], ["panel"]]
    assert [ty.ne for ty in pl.types] == [4, 2, 4]


def test_deploying_instances_share_one_function():
    """deploying_beams: the four beams' L(t), L_dot(t) and stowed mass are
    per-instance arguments with their rates as three more (pi_dot), so the
    four share one type; a local form whose rates are wrong (zero) fails the
    plan's check (energies and their partial time derivative at a random
    point) and the instance falls back to substitution."""
    m = sm.deploying_beams()
    pl = structured.plan(m.equations(), min_states=0)
    assert [len(ty.members) for ty in pl.types] == [4]
    loc = pl.types[0].members[0].local
    moving = [k for k in range(loc.pi.numel()) if not ca.SX(loc.pi_dot[k]).is_zero()]
    assert len(moving) == 3
    term = m.instances[0][0]
    assert structured._agrees(m, term, term.w, loc)
    wrong = dataclasses.replace(loc, pi_dot=ca.SX.zeros(loc.pi.numel()))
    assert not structured._agrees(m, term, term.w, wrong)


def test_c_code_holds_each_type_once(tmp_path):
    """The emitted rhs of 3 and of 9 identical beams holds the beam function
    once; the code grows only by the per-instance gathering and hub algebra,
    under 5 KB per beam (the beam function alone is ~50 KB, and the
    straight-line rhs grows by ~35 KB per beam)."""
    from generator.codegen import casadi_units
    sizes = []
    for n in (3, 9):
        c, _ = casadi_units.codegen(f"u{n}", [_structured(_hub_with(n))[0]["rhs"]])
        sizes.append(len(c))
        assert c.count("/* s_type0:(") == 1 and "_type1" not in c
    assert (sizes[1] - sizes[0]) / 6 < 5000, sizes


def _hub_with(n, **kw):
    m = generator.Model("hub_n", "hub with n beams")
    L = m.parameter("L", 5.0, "m", "length", ">0")
    hub = add_rigid_body(m, Frame.fixed(), "hub", inertia=np.diag([300.0, 350.0, 400.0]), attitude="quaternion")
    for j in range(n):
        a = 2 * np.pi * j / n
        add_beam(m, hub.frame, f"b{j}", L=L, section=Section(2.0, 300.0, 300.0),
                 root=(0.5 * np.cos(a), 0.5 * np.sin(a), 0.0), axes=sm._rot_z(a), modes=2, **kw)
    return m


def test_straight_line_path_where_the_plan_declines():
    """One instance, an energy set directly, or a constraint: the rhs stays
    the straight-line SX function, and plan() says why."""
    one = _hub_with(1)
    assert "instance term(s), fewer than" in structured.plan(one.equations())
    assert "states, fewer than" in structured.plan(_hub_with(2).equations())
    assert one.functions()["rhs"].is_a("SXFunction")
    direct = _hub_with(2)
    direct.T = direct.T * 1.0
    assert "set directly" in structured.plan(direct.equations(), 0)
    con = _hub_with(2)
    con.add_holonomic_constraint("lock", con.q[4])
    assert "constraints" in structured.plan(con.equations(), 0)


def test_energy_coupling_instances_declines():
    """A spring between two beams' modes couples them outside their terms."""
    m = _hub_with(2)
    m.add_potential_energy(5.0 * (m.q[4] - m.q[8]) ** 2)
    assert "depends on an instance" in structured.plan(m.equations(), 0)


def test_an_argument_on_another_instance_declines():
    """A field whose local vertical depends on another beam's coordinate
    couples the two outside their terms: the plan says so."""
    m = generator.Model("cross_field", "")
    L = m.parameter("L", 5.0, "m", "length", ">0")
    hub = add_rigid_body(m, Frame.fixed(), "hub", inertia=np.diag([300.0, 350.0, 400.0]), attitude="quaternion")
    add_beam(m, hub.frame, "b0", L=L, section=Section(2.0, 300.0, 300.0), root=(0.5, 0.0, 0.0), modes=1)
    other = m.q[m.q.numel() - 1]
    field = GravityGradient(1e-3, ca.vertcat(ca.cos(other), ca.sin(other), 0))
    add_beam(m, hub.frame, "b1", L=L, section=Section(2.0, 300.0, 300.0), root=(-0.5, 0.0, 0.0), axes=sm._rot_z(np.pi),
             modes=1, gravity=field)
    assert "depend" in structured.plan(m.equations(), 0) and "b1" in structured.plan(m.equations(), 0)


def test_add_instance_checks_its_arguments():
    m = generator.Model("bad_instance", "")
    q, qd = m.coordinate("c", "x", "m", "")
    with pytest.raises(generator.ModelDefinitionError, match="add_instance 'c'.*same length"):
        m.add_instance("c", 0.5 * qd ** 2, 0, 0, eta=q, eta_dot=ca.vertcat(qd, qd), frame_w=ca.SX.zeros(3))
    with pytest.raises(generator.ModelDefinitionError, match="frame_w 3 entries"):
        m.add_instance("c", 0.5 * qd ** 2, 0, 0, eta=q, eta_dot=qd, frame_w=ca.SX.zeros(2))


def test_modi_with_the_mass_centre_held_takes_the_structured_path():
    """modi_deploying with cm_shift=off (54 states, Modi et al. 1983): the
    gravity-gradient potential is the sum of the parts' own, so its six
    deploying beams (along +-x, +-y, +-z) share one function whose field
    arguments are the local vertical l(q) in each beam's axes; rhs, jvp, vjp
    and the dense jac equal the engine's (same tolerance) at points inside
    the deployment."""
    m = generator.load("modi_deploying", cm_shift="off")
    assert m.functions()["rhs"].is_a("MXFunction")
    pl = structured.plan(m.equations())
    assert [(len(ty.members), ty.equations.nf) for ty in pl.types] == [(6, 3)]
    _modi_against_the_engine(m, 11)


def _shared_columns_blocks(m):
    """The number of instances whose d l/dz_shared the jac's hub function
    outputs for the first type (the width of G_shared_0 over the shared
    columns)."""
    F, eq = _structured(m)
    hub = next(f for f in F["jac"].find_functions() if f.name().endswith("hub_jac"))
    R = hub.sparsity_out(hub.index_out("R_shared"))
    return hub.sparsity_out(hub.index_out("G_shared_0")).size2() // R.size2()


def test_signed_copies_share_the_shared_columns():
    """Modi's six beams lie along +-x, +-y, +-z of one frame with the same
    arguments: each one's local arguments are, row by row, plus or minus the
    first one's, so the jac differentiates the first one's only and maps it
    (schur._signed_copies; the equality with the engine is
    test_modi_with_the_mass_centre_held_takes_the_structured_path). The
    hub + beams vehicle, roots and axes all different, keeps one block per
    instance."""
    assert _shared_columns_blocks(generator.load("modi_deploying", cm_shift="off")) == 1
    assert _shared_columns_blocks(sm.hub_beams()) == len(structured.plan(sm.hub_beams().equations(),
                                                                          min_states=0).types[0].members)


def test_rank_updates_and_symmetric_blocks_equal_their_dense_forms():
    """The jac's rank updates as outer products (``schur._mac_rank``) equal
    ``Z + U D`` and ``schur._symmetric`` mirrors the lower triangle, which
    the lifts of S and M_ww rely on.  Random 24 x 12 x 68 matrices (the
    headline's shape): the outer products add the same terms in another
    order, so 1e-14 relative to the entries' scale (a few units of
    roundoff in sums of 12 products of order one) is the bound."""
    rng = np.random.default_rng(7)
    U, D, Z = rng.standard_normal((24, 12)), rng.standard_normal((12, 68)), rng.standard_normal((24, 68))
    Us, Ds, Zs = ca.MX.sym("U", 24, 12), ca.MX.sym("D", 12, 68), ca.MX.sym("Z", 24, 68)
    got = np.array(ca.Function("f", [Us, Ds, Zs], [schur._mac_rank(Us, Ds, Zs)])(U, D, Z))
    assert np.max(np.abs(got - (Z + U @ D))) <= 1e-14 * np.max(np.abs(U @ D))
    X = ca.SX.sym("X", 6, 6)
    S = schur._symmetric(X)
    assert all(ca.is_equal(S[i, j], X[max(i, j), min(i, j)]) for i in range(6) for j in range(6))


def _modi_against_the_engine(m, seed):
    """rhs, jvp, vjp and the dense jac of a modi_deploying variant against
    the engine's (TOL) at two points inside the deployment (t in 50..550 s,
    small deformations, parameters within 1 %)."""
    F, eq = m.functions(), m.equations()
    dx, du, dp = (ca.SX.sym(n, w.numel()) for n, w in (("dx", eq.x), ("du", eq.u), ("dp", eq.p)))
    xb = ca.SX.sym("xb", eq.nx)
    std = [eq.t, eq.x, eq.u, eq.p]
    E = ca.Function("engine", std, [eq.xdot])
    jvp = ca.Function("jvp", std + [dx, du, dp], [derivatives.jvp(eq, dx, du, dp)])
    vjp = ca.Function("vjp", std + [xb], list(derivatives.vjp(eq, xb)))
    jac = ca.Function("engine_jac", std, [eq.jacobian(w) for w in (eq.x, eq.u, eq.p)])
    rng = np.random.default_rng(seed)
    p0 = np.array(m.param_vector())
    for _ in range(2):
        t, x, p = rng.uniform(50, 550), 0.05 * rng.standard_normal(eq.nx), p0 * rng.uniform(0.99, 1.01, p0.size)
        assert _rel(F["rhs"](t, x, [], p)[0], E(t, x, [], p)) < TOL
        d = [rng.standard_normal(n) for n in (eq.nx, 0, eq.p.numel())]
        assert _rel(F["jvp"](t, x, [], p, *d)[1], jvp(t, x, [], p, *d)) < TOL
        bar = rng.standard_normal(eq.nx)
        for a, b in zip(F["vjp"](t, x, [], p, bar)[:3], vjp(t, x, [], p, bar)):
            assert _rel(a, b) < TOL
        for a, b in zip(F["jac"](t, x, [], p)[:3], jac(t, x, [], p)):
            assert _rel(a, b) < TOL


def test_add_coupling_checks_its_arguments():
    """Model.add_coupling: shares z and y come in pairs of 3-vectors, the
    coupling needs shares and is added once, after the instances."""
    m = generator.Model("bad_coupling", "")
    q, qd = m.coordinate("c", "x", "m", "")
    with pytest.raises(generator.ModelDefinitionError, match="both coupling shares z and y"):
        m.add_instance("c", 0.5 * qd ** 2, 0, 0, eta=q, eta_dot=qd, frame_w=ca.SX.zeros(3), z=ca.vertcat(qd, 0, 0))
    with pytest.raises(generator.ModelDefinitionError, match="no instance gave coupling shares"):
        m.add_coupling(1.0, ca.SX.zeros(3, 3))
    m.add_instance("c", 0.5 * qd ** 2, 0, 0, eta=q, eta_dot=qd, frame_w=ca.SX.zeros(3), z=ca.vertcat(qd, 0, 0),
                   y=ca.vertcat(q, 0, 0))
    with pytest.raises(generator.ModelDefinitionError, match="W 3 x 3"):
        m.add_coupling(1.0, ca.SX.zeros(2, 2))
    m.add_coupling(2.0, ca.DM.eye(3))
    with pytest.raises(generator.ModelDefinitionError, match="called twice"):
        m.add_coupling(2.0, ca.DM.eye(3))
    with pytest.raises(generator.ModelDefinitionError, match="after add_coupling"):
        m.add_instance("d", 0, 0, 0, eta=ca.SX(0, 1), eta_dot=ca.SX(0, 1), frame_w=ca.SX.zeros(3))
    # the energies are those of the coupling: T_c = -|Z|^2/2 mass, V_c = 1/2 Y^T W Y, against their
    # closed forms; a few double operations on numbers of order 0.1: 1e-15 relative is a few ulps
    f = ca.Function("e", [m.x], [m.T, m.V])
    T, V = f([0.3, 0.5])
    assert float(T) == pytest.approx(0.5 * 0.25 - 0.25 / 4.0, rel=1e-15)
    assert float(V) == pytest.approx(0.5 * 0.09, rel=1e-15)


def test_modi_headline_takes_the_structured_path():
    """modi_deploying's headline (cm_shift=on, 54 states, Modi et al. 1983
    eq. (5)): the shifting mass centre couples the six beams; on the
    structured path they still share one function, whose frame velocity
    carries the auxiliary velocity u (nw = 6) and whose arguments the
    gathered lambda = W Y; the symmetric vehicle's undeformed moments cancel
    exactly, so S0, n and g0 are no arguments.  rhs, jvp, vjp and the dense
    jac equal the engine's (same tolerance) at points inside the deployment,
    and the rhs factors NV + 3 pivots."""
    m = generator.load("modi_deploying")
    F = m.functions()
    assert F["rhs"].is_a("MXFunction")
    eq = m.equations()
    pl = structured.plan(eq)
    assert [(len(ty.members), ty.equations.nw, ty.equations.nf) for ty in pl.types] == [(6, 6, 3)]
    names = [pl.types[0].members[0].local.pi[k].name() for k in range(pl.types[0].members[0].local.pi.numel())]
    assert not any(n.startswith(("mass_centre_S0", "mass_centre_n", "mass_centre_g0")) for n in names)
    assert F["rhs"].numel_out(1) == eq.v.numel() + 3
    _modi_against_the_engine(m, 12)


def test_a_coupling_mass_on_the_state_declines():
    """A coupling whose mass depends on the state (a driven length's stowed
    mass, say) keeps the model on the straight-line path."""
    m = generator.Model("state_mass", "")
    qs = []
    for k in range(2):
        q, qd = m.coordinate(f"c{k}", "x", "m", "")
        m.add_instance(f"c{k}", 0.5 * qd ** 2, 0.5 * q ** 2, 0, eta=q, eta_dot=qd, frame_w=ca.SX.zeros(3),
                       z=ca.vertcat(qd, 0, 0), y=ca.vertcat(q, 0, 0))
        qs.append(q)
    m.add_coupling(10.0 + qs[0] ** 2, ca.SX.zeros(3, 3))
    assert structured.plan(m.equations(), 0) == "its coupling's mass depends on the state"


def test_coupled_and_uncoupled_types_side_by_side():
    """A coupled model in which one instance gives no shares: its type keeps
    nw = 3 (no auxiliary velocity) beside the coupled ones; rhs, jvp, vjp,
    jac, M, f, energy and momentum still equal the engine's."""
    build = functools.partial(sm.shifted_beams, panel_shares=False)
    pl = structured.plan(build().equations(), 0)
    assert sorted(ty.equations.nw for ty in pl.types) == [3, 6]
    test_structured_rhs_equals_the_engine(build)
    test_structured_derivatives_equal_the_engine(build)
    m = build()
    F, eq = _structured(m)
    E = ca.vertcat(eq.T, eq.V, eq.T + eq.V, eq.jacobi)
    t3 = [eq.t, eq.x, eq.p]
    ref = [ca.Function("g_M", t3, [ca.densify(eq.M)]), ca.Function("g_e", t3, [E]),
           ca.Function("g_h", t3, [eq.h_inertial])]
    for t, x, u, p, _ in _points(m, eq):
        assert _rel(F["mass_matrix"](t, x, p)[0], ref[0](t, x, p)) < TOL
        assert _rel(F["forcing"](t, x, u, p), ca.Function("g_f", [eq.t, eq.x, eq.u, eq.p], [eq.f])(t, x, u, p)) < TOL
        assert _rel(F["energy"](t, x, p), ref[1](t, x, p)) < TOL
        assert _rel(F["momentum"](t, x, p), ref[2](t, x, p)) < TOL


def test_an_asymmetric_modi_shares_one_type():
    """modi_deploying with five beams: the mass centre's undeformed moments
    S0, n (and g0) no longer cancel, so each beam has them as time-varying
    and field arguments; a vector argument gets rates as a whole, so that the
    beams whose own-axes S0 has a structurally zero entry share the type of
    those whose entry moves: one function for the five.  Four plates with
    two beams: one type each.  Both against the engine."""
    m = generator.load("modi_deploying", n_beams=5)
    pl = structured.plan(m.equations())
    assert [(len(ty.members), ty.equations.nw) for ty in pl.types] == [(5, 6)]
    names = [pl.types[0].members[0].local.pi[k].name() for k in range(pl.types[0].members[0].local.pi.numel())]
    assert {"mass_centre_S0_0", "mass_centre_n_0", "mass_centre_g0_0"} <= set(names)
    _modi_against_the_engine(m, 13)
    m = generator.load("modi_deploying", n_beams=2, n_plates=4)
    assert sorted(len(ty.members) for ty in structured.plan(m.equations()).types) == [2, 4]
    _modi_against_the_engine(m, 14)
