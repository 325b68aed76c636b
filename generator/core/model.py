"""The model description: coordinates, speeds, parameters, energies, forces.

A model file in ``models/`` builds one :class:`Model` from *build options*
(structural choices such as the number of modes) and declares

* generalized coordinates ``q`` and speeds: either ``q_dot`` (Lagrange) or body
  rates ``w`` of an attitude (Euler-Poincare / Boltzmann-Hamel, Samin 1975
  sec. 1) with the kinematic map ``q_dot = W(q) w``;
* inputs ``u`` and parameters ``p`` (runtime values, never baked in);
* the kinetic energy ``T``, potential ``V``, Rayleigh dissipation ``R`` and
  applied generalized forces (inputs enter here);
* holonomic constraints ``g(q, t) = 0`` and velocity constraints
  ``a(q, v, t) = A(q, t) v + b(q, t) = 0``, adjoined with multipliers;
* named outputs, the angular momentum and the nominal operating point.

Nothing here differentiates: :mod:`generator.core.lagrange` turns a ``Model`` into
equations of motion.
"""
import casadi as ca

from . import kinematics
from .declarations import (_NAME, _STRUCTURAL, DOMAINS, Attitude, Constraint, Coupling, InstanceTerm, OperatingPoint,
                           Parameter, Signal)
from .errors import DomainError, ModelDefinitionError, UnknownNameError

class Model:
    """A vehicle description.  See the module docstring and README "Write your
    own model"."""

    # derived objects, dropped whenever the description changes
    _CACHES = ("_eq", "_fun")

    def __setattr__(self, name, value):
        if name not in Model._CACHES:
            self._changed()
        if name in ("T", "V", "R") and "_instances" in self.__dict__:
            # an energy set directly (not through add_*): the recorded split of
            # the energies into instance terms and the rest no longer holds
            object.__setattr__(self, "_instances", None)
        object.__setattr__(self, name, value)

    def _changed(self):
        """Forget the derived equations and functions: the description changed
        (an energy, force, constraint, output, ... was added after
        :meth:`equations` or :meth:`functions` was called), so they are formed
        again from the whole description on next use."""
        d = self.__dict__
        for k in Model._CACHES:
            d.pop(k, None)

    def __init__(self, name, description="", options=None):
        if not _NAME.match(name):
            raise ModelDefinitionError(f"model name {name!r} must be an identifier")
        self.name = name
        self.description = description
        self.options = dict(options or {})
        self.t = ca.SX.sym("t")
        self.params = []
        self.structurals = []         # build-time parameters (not in p)
        self._rebuild = None          # set by catalogue.load: structural values -> Model
        self.inputs = []
        self.coords = []
        self.speeds = []
        self.attitudes = []
        self.outputs = []
        self.constraints = []
        self.T = ca.SX(0)
        self.V = ca.SX(0)
        self.R = ca.SX(0)
        self._instances = []          # InstanceTerm records (None: energies set directly)
        self._rest = {"T": ca.SX(0), "V": ca.SX(0), "R": ca.SX(0)}   # the energies outside them
        self._coupling = None         # a Coupling across the instances (add_coupling)
        self.Q = None                 # applied generalized forces, aligned with speeds
        self._powers = ca.SX(0)
        self._forces = []             # (force, velocity) pairs
        self.h_inertial = None        # angular momentum, inertial components
        self.h_body = None
        self.operating_point = None
        self.conditions = []          # (g(p), doc): g >= 0 required
        self.structural_rates = []    # expressions of p: rates whose +-i*rate eigenvalues are kinematic
        self.angle_form = True        # flipped off by a body-rate attitude
        self.independent = "t"
        self.stiff = False            # simulate with BDF instead of Adams
        self.baumgarte = 0.0          # Baumgarte rate (1/s) of the constraint rows
        self.drives = []              # (speed symbol, acceleration): driven (rheonomic) coordinates
        self.breakpoints = []         # expressions of p: times where a prescribed motion's velocity jumps
        self.dependent = []           # coordinates solved for by consistent initialisation
        self.notes = []
        self._names = set()
        self._kin = []                # (q, q_dot) pairs of Lagrange coordinates
        self.parts = []
        # ----- declarations read by analyses (set by model files; None: not declared) -----
        self.nutation = None          # analysis.nutation.NutationSpec: how to find the nutation mode
        self.c2_parity = None         # analysis.dualspin.C2Parity: states odd/even under a half turn
        self.samin = None             # dict describing Samin's form (frame, beta, w_frame, kind)
        self.stability_reference = None  # build options of the attached-frame variant (energy-momentum)
        self.time_variation = None    # expression of p: 0 iff the linearization along x0(t) is constant
        self.derived_columns = {}     # name -> expression of p: extra columns of a sweep table
        self.extras = {}              # model-specific objects kept for inspection (unused by the engine)

    # ----- declarations --------------------------------------------------
    def _claim(self, name, what):
        if not _NAME.match(name):
            raise ModelDefinitionError(f"{what} name {name!r} of model {self.name} is not an identifier")
        if name in self._names:
            raise ModelDefinitionError(f"{what} name {name!r} is declared twice in model {self.name}")
        self._names.add(name)

    def part(self, name, kind, doc=""):
        """Record a physical part (for documentation and reports)."""
        self._changed()
        self.parts.append((name, kind, doc))
        return name

    def parameter(self, name, default, unit, doc, domain="real", structural=False):
        """Declare a runtime parameter and return its SX symbol."""
        self._changed()
        self._claim(name, "parameter")
        if domain not in DOMAINS:
            raise ModelDefinitionError(f"parameter {name!r}: domain must be one of {DOMAINS}")
        p = Parameter(name, float(default), unit, doc, domain, structural, ca.SX.sym(name))
        p.check(default)
        self.params.append(p)
        return p.sym

    def structural(self, name, default, unit, doc, domain="real"):
        """Declare a *structural* parameter: fixed at build time (it feeds a
        numeric step CasADi cannot differentiate or emit, e.g. a Ritz
        eigen-decomposition), recorded in the JSON, not part of ``p``.
        Returns its value as a float.  ``--set`` on it rebuilds the model."""
        self._changed()
        self._claim(name, "structural parameter")
        if domain not in DOMAINS:
            raise ModelDefinitionError(f"parameter {name!r}: domain must be one of {DOMAINS}")
        prm = Parameter(name, float(default), unit, doc, domain, True)
        overrides = _STRUCTURAL.get() or {}
        prm.value = prm.check(overrides.get(name, default))
        self.structurals.append(prm)
        return prm.value

    def set_rebuilder(self, rebuild):
        """Declare how to build this model again for new structural values:
        ``rebuild(values)`` returns a new model, ``values`` mapping every
        structural parameter to its value (the catalogue sets this)."""
        self._rebuild = rebuild

    def rebuilt_for(self, params):
        """``(model, runtime_params)``: this model, or a rebuild of it when
        ``params`` changes a structural parameter."""
        params = dict(params or {})
        built = {p.name: p for p in self.structurals}
        changes = {k: params.pop(k) for k in list(params) if k in built}
        changed = {k: built[k].check(v) for k, v in changes.items()}
        if any(v != built[k].value for k, v in changed.items()):
            if self._rebuild is None:
                raise ModelDefinitionError(
                    f"model {self.name} was not built from the catalogue, so structural "
                    f"parameters ({', '.join(changed)}) cannot be changed at run time")
            values = {p.name: p.value for p in self.structurals}
            values.update(changed)
            return self._rebuild(values), params
        return self, params

    def input(self, name, unit, doc):
        """Declare an input (control or disturbance) and return its SX symbol."""
        self._changed()
        self._claim(name, "input")
        s = Signal(name, unit, doc, ca.SX.sym(name))
        self.inputs.append(s)
        return s.sym

    def coordinate(self, part, coord, unit="rad", doc="", cyclic=False):
        """Declare a Lagrange coordinate ``<part>_<coord>`` with speed
        ``<part>_<coord>_dot``.  Returns ``(q, q_dot)`` SX symbols."""
        self._changed()
        name = f"{part}_{coord}"
        self._claim(name, "coordinate")
        self._claim(name + "_dot", "speed")
        q = Signal(name, unit, doc, ca.SX.sym(name), cyclic)
        rate_unit = f"{unit}/s" if unit else "1/s"
        v = Signal(name + "_dot", rate_unit, f"rate of {name}", ca.SX.sym(name + "_dot"))
        self.coords.append(q)
        self.speeds.append(v)
        self._kin.append((q.sym, v.sym))
        return q.sym, v.sym

    def attitude(self, part, parametrization="321", doc="", cyclic=(True, False, False)):
        """Declare an inertially referenced attitude of ``part`` with body rates
        ``<part>_w1..w3`` as quasi-velocities.

        ``parametrization`` is a rotation sequence (coordinates
        ``<part>_th1..th3``, the successive rotation angles) or
        ``"quaternion"`` (coordinates ``<part>_q0..q3``, scalar first).
        ``cyclic`` flags which Euler angles are cyclic (for a free body the
        first one, about the inertial axis).
        """
        self._changed()
        if parametrization == "quaternion":
            names = [f"{part}_q{i}" for i in range(4)]
            units = [""] * 4
            cyc = (False,) * 4
        else:
            kinematics.check_sequence(parametrization)
            names = [f"{part}_th{i}" for i in (1, 2, 3)]
            units = ["rad"] * 3
            cyc = tuple(cyclic)
        for n in names:
            self._claim(n, "coordinate")
        wn = [f"{part}_w{i}" for i in (1, 2, 3)]
        for n in wn:
            self._claim(n, "speed")
        qs = [Signal(n, u, f"attitude of {part}", ca.SX.sym(n), c, parametrization == "quaternion")
              for n, u, c in zip(names, units, cyc)]
        ws = [Signal(n, "rad/s", f"body rate of {part} about its axis {i + 1}", ca.SX.sym(n))
              for i, n in enumerate(wn)]
        q = ca.vertcat(*[s.sym for s in qs])
        w = ca.vertcat(*[s.sym for s in ws])
        if parametrization == "quaternion":
            # divided by |q|^2: exactly orthogonal even when integration drifts off the unit sphere
            W, sing = kinematics.quaternion_kinematics(q), None
            C = kinematics.dcm_from_quaternion(q) / ca.dot(q, q)
        else:
            W = kinematics.euler_kinematics(parametrization, q)
            C = kinematics.dcm_from_euler(parametrization, q)
            sing = kinematics.euler_singularity(parametrization, q)
        self.coords.extend(qs)
        self.speeds.extend(ws)
        att = Attitude(part, parametrization, q, w, W, C, sing)
        self.attitudes.append(att)
        self.angle_form = False
        return att

    def _add_energy(self, key, term, rest=True):
        self._changed()
        object.__setattr__(self, key, getattr(self, key) + term)
        if rest:
            self._rest[key] = self._rest[key] + term

    def add_kinetic_energy(self, T):
        """Add a term to T(q, v, t, p)."""
        self._add_energy("T", T)

    def add_potential_energy(self, V):
        """Add a term to V(q, t, p) (must not depend on speeds)."""
        self._add_energy("V", V)

    def add_dissipation(self, R):
        """Add a term to the Rayleigh function R(q, v); the force is -dR/dv."""
        self._add_energy("R", R)

    def add_instance(self, name, T, V, R, *, eta, eta_dot, frame_w, local=None, z=None, y=None):
        """Add the energies ``T``, ``V``, ``R`` of the component instance
        ``name``, whose own Lagrange coordinates and speeds are ``eta`` and
        ``eta_dot`` and which hangs on a frame of angular velocity
        ``frame_w``, and record them as one instance term (an
        :class:`~generator.core.declarations.InstanceTerm`).  The equations
        are those of adding the three energies; the record lets the
        structured path (:mod:`generator.core.structured`) differentiate
        each instance apart and share one function between identical ones.
        ``local``: a callable returning the instance's
        :class:`~generator.core.declarations.LocalForm`, or ``None``.
        ``z``, ``y``: the instance's shares (3-vectors in the hub's axes) of
        the aggregates of the coupling :meth:`add_coupling` adds."""
        eta, eta_dot, frame_w = ca.SX(eta), ca.SX(eta_dot), ca.SX(frame_w)
        if eta.numel() != eta_dot.numel() or frame_w.numel() != 3:
            raise ModelDefinitionError(
                f"add_instance {name!r} of model {self.name}: eta and eta_dot must have the same length "
                f"(got {eta.numel()} and {eta_dot.numel()}) and frame_w 3 entries (got {frame_w.numel()})")
        if (z is None) != (y is None) or any(a is not None and ca.SX(a).numel() != 3 for a in (z, y)):
            raise ModelDefinitionError(
                f"add_instance {name!r} of model {self.name}: give both coupling shares z and y, 3 entries each")
        if self._coupling is not None:
            raise ModelDefinitionError(f"add_instance {name!r} of model {self.name}: after add_coupling")
        for key, term in (("T", T), ("V", V), ("R", R)):
            self._add_energy(key, term, rest=False)
        if self._instances is not None:
            self._instances.append(InstanceTerm(name, ca.SX(T), ca.SX(V), ca.SX(R), eta, eta_dot, frame_w, local,
                                                None if z is None else ca.SX(z), None if y is None else ca.SX(y)))

    def add_coupling(self, mass, W):
        """Add the energies that couple every instance that gave shares
        ``z``, ``y`` (:meth:`add_instance`): ``T_c = -|Z|^2/(2 mass)`` and
        ``V_c = 1/2 Y^T W Y`` with ``Z = sum z_k``, ``Y = sum y_k`` (a
        :class:`~generator.core.declarations.Coupling`: ``mass`` of the time
        and the parameters, ``W`` 3 x 3 symmetric; a mass that depends on
        the state, such as a driven length's, keeps the model on the
        straight-line path).  Koenig's theorem with a
        mass centre that the deformations move is of this form (Modi et al.
        1983 eq. (5)); the structured path keeps it off the instances'
        blocks (docs/structured.md)."""
        if self._coupling is not None:
            raise ModelDefinitionError(f"add_coupling of model {self.name}: called twice")
        W = ca.SX(W)
        if W.shape != (3, 3) or ca.SX(mass).numel() != 1:
            raise ModelDefinitionError(f"add_coupling of model {self.name}: mass must be a scalar and W 3 x 3")
        shares = [t for t in (self._instances or []) if t.z is not None]
        if not shares:
            raise ModelDefinitionError(f"add_coupling of model {self.name}: no instance gave coupling shares")
        Z = sum((t.z for t in shares), ca.SX.zeros(3))
        Y = sum((t.y for t in shares), ca.SX.zeros(3))
        self._add_energy("T", -ca.dot(Z, Z) / (2 * mass), rest=False)
        self._add_energy("V", 0.5 * ca.dot(Y, ca.mtimes(W, Y)), rest=False)
        self._coupling = Coupling(ca.SX(mass), W, Z, Y)

    @property
    def coupling(self):
        """The :class:`~generator.core.declarations.Coupling` of
        :meth:`add_coupling`, or ``None``."""
        return self._coupling

    @property
    def instances(self):
        """The recorded instance terms (:meth:`add_instance`) and the
        energies outside them, ``(terms, {"T", "V", "R"})``, or ``None``
        when an energy was set directly (``m.T = ...``) after them."""
        if self._instances is None:
            return None
        return list(self._instances), dict(self._rest)

    def add_force(self, force, velocity):
        """Add an applied force (or torque) ``force`` acting where the velocity
        (or angular velocity) is ``velocity``, an expression linear in the
        speeds.  Its generalized force is ``Q = (d velocity / d v)^T force``
        (virtual power with the force held fixed), so ``force`` may depend on
        speeds and inputs: a body torque ``L`` is ``add_force(L, w)``, a
        feedback torque ``k * w1`` about axis 1 is ``add_force(k * w[0], w[0])``."""
        self._changed()
        self._forces.append((ca.SX(force), ca.SX(velocity)))

    def add_power(self, P):
        """Add applied power ``P = sum_k Q_k v_k`` with coefficients ``Q_k``
        that do not depend on the speeds (e.g. ``T_motor * sigma_dot``);
        ``Q = dP/dv``.  For speed-dependent forces use :meth:`add_force`."""
        self._changed()
        self._powers = self._powers + P

    def drive(self, speed, acceleration):
        """Prescribe the acceleration of the Lagrange speed ``speed`` (an SX
        symbol returned by :meth:`coordinate`) as ``acceleration``, an
        expression of (t, q, v, u, p), e.g. an input: a driven coordinate such
        as a deployed length L with L_ddot supplied by the user.  Its own
        Lagrange equation (which would give the actuator force) is replaced by
        ``v_dot = acceleration`` and the coupling ``M[:, k] acceleration``
        moves to the forcing of the other rows, so M stays a function of
        (t, q, p)."""
        self._changed()
        names = {s.name for s in self.speeds}
        if not isinstance(speed, ca.SX) or not speed.is_symbolic() or speed.name() not in names:
            raise ModelDefinitionError(f"drive of model {self.name}: {speed!r} is not a declared speed")
        if speed.name() not in {vs.name() for _, vs in self._kin}:
            raise ModelDefinitionError(f"drive of model {self.name}: {speed.name()!r} is not a Lagrange speed")
        self.drives.append((speed, ca.SX(acceleration)))

    def add_holonomic_constraint(self, name, g):
        """Adjoin ``g(q, t) = 0`` (scalar or vector) with multipliers."""
        self._changed()
        self.constraints.append(Constraint(name, ca.SX(g), "holonomic"))

    def add_velocity_constraint(self, name, a):
        """Adjoin ``a = A(q, t) v + b(q, t) = 0`` (linear in the speeds)."""
        self._changed()
        self.constraints.append(Constraint(name, ca.SX(a), "velocity"))

    def add_output(self, name, expr, unit, doc):
        """Declare a named output y(t, x, u, p)."""
        self._changed()
        self._claim(name, "output")
        self.outputs.append((Signal(name, unit, doc), ca.SX(expr)))

    def set_angular_momentum(self, h_inertial, h_body=None):
        """Declare the total angular momentum (inertial components; body
        components optional).  Models with one body-rate attitude get
        ``H_B = dT/dw`` by default (Samin 1975 sec. 1: dT/dw = J w + h)."""
        self._changed()
        self.h_inertial = ca.SX(h_inertial)
        self.h_body = None if h_body is None else ca.SX(h_body)

    def set_operating_point(self, x=None, u=None, kind="steady", doc=""):
        """The nominal operating point at t = 0, as expressions of parameters.
        States not named are 0.  Cyclic coordinates advance at their rates."""
        self._changed()
        if kind not in ("equilibrium", "steady", "nominal"):
            raise ModelDefinitionError("operating point kind must be equilibrium, steady or nominal")
        self.operating_point = OperatingPoint(dict(x or {}), dict(u or {}), kind, doc)

    def add_parameter_condition(self, expr, doc):
        """Require ``expr(p) >= 0`` for valid parameters, e.g. the inertia
        triangle inequality ``I1 + I2 - I3``.  ``doc`` says what is violated."""
        self._changed()
        self.conditions.append((ca.SX(expr), doc))

    def add_note(self, text):
        """Record a note on how the model was built (shown by describe and
        in the generated README)."""
        self._changed()
        self.notes.append(str(text))

    def add_breakpoint(self, time):
        """Declare a time (expression of p) where a prescribed motion's
        velocity jumps: simulation stops there and restarts with the
        generalized momenta kept continuous."""
        self._changed()
        self.breakpoints.append(ca.SX(time))

    def add_structural_rate(self, rate):
        """Declare a rate (expression of p) whose eigenvalue pair +-i*rate is
        kinematic, e.g. the spin rate seen by inertially referenced angles."""
        self._changed()
        self.structural_rates.append(ca.SX(rate))

    # ----- whole-model transforms ---------------------------------------
    def change_independent_variable(self, rate, name, unit="rad"):
        """Make ``name`` (ds/dt = ``rate`` > 0, an expression of ``m.t``, which
        from now on stands for s) the independent variable of a model whose
        energies, forces and outputs were written with physical time rates.

        With q_dot = rate q' (q' = dq/ds, the new speeds) the action is
        int L dt = int L/rate ds, so Hamilton's principle in s has the
        Lagrangian L~(q, q', s) = L(q, rate q', t(s))/rate and the engine's
        Lagrange equations in s are exactly the time equations divided by
        ``rate`` (change of independent variable in a variational principle).
        Generalized forces scale as Q~ = Q/rate (virtual work per ds),
        Rayleigh functions as R~ = R(rate q')/rate^2.  Outputs and the
        momentum are expressed with physical rates.  Speeds get units per
        ``unit``, the operating point's speeds and the structural rates are
        divided by the rate at s = 0; energies reported by the model are the
        scaled T/rate, V/rate.  Lagrange coordinates only, no constraints."""
        self._changed()
        if self.attitudes:
            raise ModelDefinitionError(
                f"model {self.name}: the independent variable {name} needs Lagrange "
                "coordinates, not body-rate attitudes")
        if self.constraints:
            raise ModelDefinitionError(f"model {self.name}: constraints are not supported with "
                                       f"the independent variable {name}")
        if self.independent != "t":
            raise ModelDefinitionError(f"model {self.name} already has independent variable "
                                       f"{self.independent!r}")
        v = self.v
        vs = rate * v

        def phys(e):
            return ca.substitute(ca.SX(e), v, vs)
        self.T = phys(self.T) / rate
        self.V = self.V / rate
        self.R = phys(self.R) / rate ** 2
        self._powers = phys(self._powers) / rate ** 2
        self._forces = [(phys(F) / rate ** 2, phys(vel)) for F, vel in self._forces]
        self.outputs = [(s, phys(e)) for s, e in self.outputs]
        if self.h_inertial is not None:
            self.h_inertial = phys(self.h_inertial)
            self.h_body = None if self.h_body is None else phys(self.h_body)
        rate0 = ca.substitute(rate, self.t, 0)
        names = {s.name for s in self.speeds}
        for s in self.speeds:
            s.unit = s.unit[:-2] + "/" + unit if s.unit.endswith("/s") else s.unit + "/" + unit
            s.doc = f"d/d{name} of {s.name[:-4]}"
        if self.operating_point is not None:
            op = self.operating_point
            op.x = {k: (val / rate0 if k in names else val) for k, val in op.x.items()}
        self.structural_rates = [r / rate0 for r in self.structural_rates]
        self.independent = name
        return self

    # ----- views ---------------------------------------------------------
    @property
    def lagrange_coordinates(self):
        """``[(q, q_dot)]``: the Lagrange coordinates (not attitude
        coordinates) with their speeds, as SX symbols, in declaration order."""
        return list(self._kin)

    @property
    def q(self):
        return ca.vertcat(*[c.sym for c in self.coords]) if self.coords else ca.SX(0, 1)

    @property
    def v(self):
        return ca.vertcat(*[s.sym for s in self.speeds]) if self.speeds else ca.SX(0, 1)

    @property
    def x(self):
        return ca.vertcat(self.q, self.v)

    @property
    def u(self):
        return ca.vertcat(*[s.sym for s in self.inputs]) if self.inputs else ca.SX(0, 1)

    @property
    def p(self):
        return ca.vertcat(*[s.sym for s in self.params]) if self.params else ca.SX(0, 1)

    @property
    def state_names(self):
        return [c.name for c in self.coords] + [s.name for s in self.speeds]

    @property
    def state_units(self):
        return [c.unit for c in self.coords] + [s.unit for s in self.speeds]

    @property
    def param_names(self):
        return [p.name for p in self.params]

    @property
    def input_names(self):
        return [s.name for s in self.inputs]

    @property
    def output_names(self):
        return [s.name for s, _ in self.outputs]

    def param(self, name):
        for p in self.params:
            if p.name == name:
                return p
        raise UnknownNameError("parameter", name,
                               self.param_names + [p.name for p in self.structurals], self.name)

    @property
    def generalized_forces(self):
        """Applied generalized forces Q(q, v, u, t, p) aligned with the speeds."""
        v = self.v
        if not v.numel():
            return ca.SX(0, 1)
        Q = ca.jacobian(self._powers, v).T
        if ca.depends_on(Q, v):
            raise ModelDefinitionError(
                f"add_power of model {self.name} got a power whose force depends on the speeds; "
                "use add_force(force, velocity) for dampers or rate feedback")
        for F, vel in self._forces:
            Jv = ca.jacobian(vel, v)
            if ca.depends_on(Jv, v):
                raise ModelDefinitionError(
                    f"add_force of model {self.name}: the velocity must be linear in the speeds")
            Q = Q + ca.mtimes(Jv.T, F)
        return Q

    def qdot(self):
        """The kinematic map q_dot = K(q) v (block diagonal)."""
        nq = self.q.numel()
        out = [None] * nq
        qidx = {c.name: i for i, c in enumerate(self.coords)}
        for qs, vs in self._kin:
            out[qidx[qs.name()]] = vs
        for att in self.attitudes:
            qd = ca.mtimes(att.W, att.w)
            for k in range(att.q.numel()):
                out[qidx[att.q[k].name()]] = qd[k]
        return ca.vertcat(*out) if nq else ca.SX(0, 1)

    def default_params(self):
        return {p.name: p.default for p in self.params}

    def resolve_params(self, values=None):
        """Defaults overridden by ``values`` (name -> number), validated as
        ``<v>_check_params`` does: domains, conditions, then the pivot test
        of M at the operating point at t = 0 (:mod:`.paramcheck`)."""
        out = self.default_params()
        built = {p.name: p for p in self.structurals}
        for k, v in (values or {}).items():
            if k in built:
                if built[k].check(v) != built[k].value:
                    raise ModelDefinitionError(
                        f"{k!r} is a structural parameter of {self.name} (built with "
                        f"{built[k].value:g}); use Model.rebuilt_for or the CLI --set, which rebuild")
                continue
            out[k] = self.param(k).check(v)
        if self.conditions:
            pv = [out[p.name] for p in self.params]
            for g, doc in self.conditions:
                val = float(ca.Function("g", [self.p], [g])(pv))
                if val < 0:
                    used = ", ".join(f"{s.name()}={out[s.name()]:g}" for s in ca.symvar(g))
                    raise DomainError(f"parameters of {self.name} violate: {doc} ({used})")
        from .paramcheck import check_mass_at_operating_point   # the rule of <v>_check_params
        check_mass_at_operating_point(self, [out[p.name] for p in self.params])
        return out

    def param_vector(self, values=None):
        vals = self.resolve_params(values)
        return [vals[p.name] for p in self.params]

    # ----- derived objects (cached) ----------------------------------------
    def equations(self):
        """The symbolic :class:`~generator.core.lagrange.Equations` (derived once)."""
        if "_eq" not in self.__dict__:
            from .lagrange import derive
            self._eq = derive(self, self.baumgarte)
        return self._eq

    def functions(self):
        """The function table (:mod:`generator.core.functions`): the CasADi
        Functions the generated C calls, under the C names (rhs, jac, jvp,
        vjp, mass_matrix, forcing, energy, momentum, outputs,
        operating_point, ...) with the C functions' inputs and outputs."""
        if "_fun" not in self.__dict__:
            from .functions import build
            self._fun = build(self.equations())
        return self._fun

    def linearization_function(self):
        """The linearization as a CasADi Function of (t, p): x0, u0, A, B
        (and M, C, K, F for Lagrange-rate models)."""
        from .linearize import symbolic
        return symbolic(self)
