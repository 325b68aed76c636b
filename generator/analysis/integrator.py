"""A CVODES integrator built once and run many times.

:func:`generator.analysis.simulate.simulate` builds its integrator for one
call.  A dispersion campaign integrates the same model on the same sample
grid thousands of times with different parameters, inputs and initial
states, so :class:`Integrator` builds CVODES (and the Functions that
post-process a trajectory: energies, outputs, LDL^T pivots, the attitude
singularity margin) once per model, grid, method and tolerances, and
:meth:`Integrator.run` takes ``(x0, u, p)``.  Reusing it gives bit for bit
the result of a fresh one (CVODES is re-initialised on every call).

The plant is either the model's SX equations, evaluated by CasADi's
virtual machine (the default, exactly :func:`simulate`'s integration), or
any pair of CasADi Functions with the signatures of the function table's
``rhs`` and ``jac`` (:mod:`generator.core.functions`)::

    rhs(t, x, u, p) -> (xdot, ...)                 only the first output is used
    jac(t, x, u, p) -> (dfdx, dfdu, dfdp, ...)     dense or compressed column

for instance ``casadi.external`` Functions of a compiled library (the
application layer builds those; this layer never imports the code
generator).  The Newton matrix of BDF then uses ``jac``'s exact ``dfdx``
(a custom Jacobian of the right-hand side), never finite differences.

Variants whose integration needs more than rhs and Jacobian keep the
virtual-machine path: a model with ``breakpoints`` (a prescribed velocity
that jumps, e.g. the end of a constant-rate deployment) is integrated
piecewise with the generalized momenta continuous across each breakpoint,
which takes ``dT/dv`` and ``M`` from the SX equations; such a model with a
Function plant raises :class:`UnsupportedModelError`.
"""
import re

import casadi as ca
import numpy as np

from ..core.errors import SimulationError, UnsupportedModelError
from .simulate import ATOL, GIMBAL_TOL, RTOL, Trajectory

METHODS = ("adams", "bdf")


def plant_function(eq, rhs, jac):
    """The right-hand side ``f(t, x, up)`` (``up = [u; p]``) as an MX Function
    calling ``rhs``, with ``jac``'s ``dfdx``, ``dfdu``, ``dfdp`` as its
    custom Jacobian."""
    nx, nu, np_ = eq.nx, eq.u.numel(), eq.p.numel()
    for F, what, nout in ((rhs, "rhs", 1), (jac, "jac", 3)):
        if F.n_in() < 4 or F.n_out() < nout:
            raise UnsupportedModelError(
                f"the {what} plant Function {F.name()!r} must take (t, x, u, p) and return "
                f"{'xdot' if what == 'rhs' else 'dfdx, dfdu, dfdp'} first")
        sizes = [F.size1_in(k) * F.size2_in(k) for k in range(4)]
        if sizes != [1, nx, nu, np_]:
            raise UnsupportedModelError(
                f"the {what} plant Function {F.name()!r} takes inputs of sizes {sizes}, "
                f"the model needs [1, {nx}, {nu}, {np_}] (t, x, u, p)")
    t, x, up = ca.MX.sym("t"), ca.MX.sym("x", nx), ca.MX.sym("up", nu + np_)
    u, p = up[:nu], up[nu:]
    J = jac(t, x, u, p)
    jf = ca.Function("jac_plant_rhs", [t, x, up, ca.MX.sym("out_xdot", nx)],
                     [ca.MX(nx, 1), J[0], ca.horzcat(J[1], J[2])],
                     ["t", "x", "up", "out_xdot"], ["jac_xdot_t", "jac_xdot_x", "jac_xdot_up"])
    return ca.Function("plant_rhs", [t, x, up], [rhs(t, x, u, p)[0]], ["t", "x", "up"], ["xdot"],
                       {"custom_jacobian": jf, "jac_penalty": 0})


def plant_dae(model, eq, plant, function=False):
    """The DAE dict ``{"x", "p", "t", "ode"}`` (MX, ``p = [u; p]``) of a Function
    plant ``{"rhs", "jac"}`` (see :func:`plant_function`), for
    :func:`~generator.analysis.simulate.simulate`; with ``function`` the
    right-hand side ``f(t, x, [u; p])`` itself."""
    if model.breakpoints:
        raise UnsupportedModelError(
            f"{model.name} has breakpoints (a prescribed velocity jumps): its integration needs the momentum "
            "jump of the SX equations; simulate it without a compiled plant")
    f = plant_function(eq, plant["rhs"], plant["jac"])
    if function:
        return f
    t, x, up = ca.MX.sym("t"), ca.MX.sym("x", eq.nx), ca.MX.sym("up", eq.u.numel() + eq.p.numel())
    return {"x": x, "p": up, "t": t, "ode": f(t, x, up)}


def _dae_function(f):
    """CasADi's DAE Function layout (t, x, z, p, u) -> (ode, alg, quad, zero) around f(t, x, up)."""
    t, x, up = ca.MX.sym("t"), ca.MX.sym("x", f.size1_in(1)), ca.MX.sym("p", f.size1_in(2))
    e = ca.MX(0, 1)
    return ca.Function("plant_dae", [t, x, e, up, e], [f(t, x, up), e, e, e],
                       ca.dyn_in(), ca.dyn_out())


class Integrator:
    """CVODES for ``model`` sampled on ``grid`` (``grid[0]`` the initial time),
    built once.  ``plant``: None (the SX equations) or ``{"rhs": F, "jac": G}``
    (see the module docstring).  ``max_step``: CVODES' largest step (None:
    unbounded)."""

    def __init__(self, model, grid, method=None, rtol=RTOL, atol=ATOL, max_step=None, plant=None):
        self.model = model
        eq = self.eq = model.equations()
        self.grid = np.asarray(grid, float)
        if self.grid.ndim != 1 or len(self.grid) < 2 or not np.all(np.diff(self.grid) > 0):
            raise SimulationError("the sample grid needs two or more increasing times")
        method = method or ("bdf" if model.stiff else "adams")
        if method not in METHODS:
            raise SimulationError(f"integration method must be adams or bdf, got {method!r}")
        for name, v in (("rtol", rtol), ("atol", atol)):
            if not (isinstance(v, (int, float)) and v > 0):
                raise SimulationError(f"{name} must be a number > 0, got {v!r}")
        self.method = method
        self.opts = {"abstol": float(atol), "reltol": float(rtol), "max_num_steps": 1000000,
                     "linear_multistep_method": method, "show_eval_warnings": False,
                     "disable_internal_warnings": True}
        if max_step is not None:
            if not (isinstance(max_step, (int, float)) and max_step > 0):
                raise SimulationError(f"max_step must be a number > 0, got {max_step!r}")
            self.opts["max_step_size"] = float(max_step)
        self.nu, self.np = eq.u.numel(), eq.p.numel()
        self.compiled = plant is not None
        self._tb = ca.Function("breakpoints", [eq.p], [ca.vertcat(*[ca.SX(b) for b in model.breakpoints])]) \
            if model.breakpoints else None
        up = ca.SX.sym("up", self.nu + self.np)
        ode = ca.substitute(eq.xdot, ca.vertcat(eq.u, eq.p), up)
        if self._tb is not None:
            if plant is not None:
                raise UnsupportedModelError(
                    f"{model.name} has breakpoints (a prescribed velocity jumps): its integration needs "
                    "the momentum jump of the SX equations, so it runs on CasADi's virtual machine")
            self._piecewise(ode, up)
        elif plant is not None:
            dae = _dae_function(plant_function(eq, plant["rhs"], plant["jac"]))
            self._F = ca.integrator("campaign", "cvodes", dae, float(self.grid[0]), self.grid[1:], self.opts)
        else:
            self._F = ca.integrator("campaign", "cvodes", {"x": eq.x, "p": up, "t": eq.t, "ode": ode},
                                    float(self.grid[0]), self.grid[1:], self.opts)
        self._post()

    def _piecewise(self, ode, up):
        """One integrator over a normalized segment tau in [0, 1] from ta to tb,
        and the momentum map, for models with breakpoints."""
        eq = self.eq
        ta, tb, tau = ca.SX.sym("ta"), ca.SX.sym("tb"), ca.SX.sym("tau")
        span = tb - ta
        seg = span * ca.substitute(ode, eq.t, ta + tau * span)
        self._seg = ca.integrator("campaign_piece", "cvodes",
                                  {"x": eq.x, "p": ca.vertcat(up, ta, tb), "t": tau, "ode": seg},
                                  0.0, [1.0], self.opts)
        self._jump = ca.Function("jump", [eq.t, eq.x, eq.p], [ca.gradient(eq.T, eq.v), eq.M])

    def _post(self):
        """Functions evaluated on the whole trajectory at once (built once)."""
        eq, n = self.eq, len(self.grid)
        F = self.model.functions()
        self._energy = F["energy"].map(n)
        self._outputs = F["outputs"].map(n) if eq.y.numel() else None
        self._rhs = F["rhs"].map(n)
        sing = [att for att in self.model.attitudes if att.singularity is not None]
        self._sing = ca.Function("sing", [eq.x], [ca.vertcat(*[a.singularity for a in sing])]).map(n) \
            if sing else None
        self._sing_parts = [a for a in sing]

    def run(self, x0, u, p):
        """States at every grid time, shape ``(len(grid), nx)`` (row 0 is ``x0``).
        Raises :class:`SimulationError` when CVODES fails."""
        x0 = np.asarray(x0, float).ravel()
        up = np.concatenate([np.asarray(u, float).ravel(), np.asarray(p, float).ravel()])
        try:
            if self._tb is None:
                xf = np.array(self._F(x0=x0, p=up)["xf"], float).T
            else:
                xf = self._run_piecewise(x0, up, np.asarray(p, float).ravel())
        except RuntimeError as exc:
            flag = re.search(r"CV_[A-Z_]+", str(exc))
            why = flag.group(0) if flag else str(exc).strip().splitlines()[-1][:200]
            if flag and "RHSFUNC" in why:
                why += " (the right-hand side became NaN or infinite)"
            raise SimulationError(f"integration of {self.model.name} failed: {why}") from None
        return np.vstack([x0, xf])

    def _run_piecewise(self, x0, up, p):
        """Segments between samples and breakpoints; at a breakpoint the speeds
        jump so that the generalized momenta dT/dv are continuous (the rule of
        :func:`generator.analysis.simulate.simulate`)."""
        grid = self.grid
        tb = sorted({float(v) for v in np.array(self._tb(p), float).ravel()})
        tb = [t for t in tb if grid[0] < t < grid[-1]]
        nq = self.eq.q.numel()
        x, t, out = x0.copy(), float(grid[0]), []
        samples = set(grid[1:].tolist())
        for ts in sorted(samples | set(tb)):
            end = ts - 8 * np.spacing(ts) if ts in tb else ts
            x = np.array(self._seg(x0=x, p=np.concatenate([up, [t, end]]))["xf"], float).ravel()
            t = ts
            if ts in tb:
                eps = 1e-10 * max(1.0, abs(ts))
                p_minus, _ = (np.array(a, float) for a in self._jump(ts - eps, x, p))
                p_plus, Mp = (np.array(a, float) for a in self._jump(ts + eps, x, p))
                x[nq:] += np.linalg.solve(Mp, (p_minus - p_plus).ravel())
            if ts in samples:
                out.append(x.copy())
        return np.array(out)

    def trajectory(self, X, u, p):
        """:class:`Trajectory` of states ``X`` (from :meth:`run`): energies and
        outputs at every sample.  Raises :class:`SimulationError` at gimbal lock
        of an Euler-angle attitude."""
        n = len(self.grid)
        P = np.tile(np.asarray(p, float).ravel(), (n, 1)).T
        U = np.tile(np.asarray(u, float).ravel(), (n, 1)).T
        if self._sing is not None:
            d = np.abs(np.array(self._sing(X.T), float))
            for k, att in enumerate(self._sing_parts):
                if np.min(d[k]) < GIMBAL_TOL:
                    j = int(np.argmin(d[k]))
                    raise SimulationError(
                        f"attitude of {att.part!r} ({att.parametrization} Euler angles) reached gimbal "
                        f"lock at sample {j} (|det| = {d[k, j]:.2e})")
        e = np.array(self._energy(self.grid, X.T, P), float)
        y = np.array(self._outputs(self.grid, X.T, U, P), float).T if self._outputs is not None else None
        m = self.model
        units = dict(zip(m.state_names, m.state_units))
        units.update({s.name: s.unit for s in m.inputs})
        units.update({s.name: s.unit for s, _ in m.outputs})
        return Trajectory(t=self.grid.copy(), x=X, names=list(m.state_names),
                          energy={"T": e[0], "V": e[1], "E": e[2], "jacobi": e[3]}, y=y,
                          output_names=list(m.output_names), u=U.T, input_names=list(m.input_names),
                          units=units)

    def pivots(self, X, u, p):
        """``(pivots, scales)`` of the LDL^T factorizations at every sample,
        shapes ``(n, npiv)`` and ``(n, nscale)``."""
        n = len(self.grid)
        P = np.tile(np.asarray(p, float).ravel(), (n, 1)).T
        U = np.tile(np.asarray(u, float).ravel(), (n, 1)).T
        out = self._rhs(self.grid, X.T, U, P)
        return np.array(out[1], float).T, np.array(out[2], float).T
