"""Per-instance arguments: building a component once in local symbols so that
identical instances share one function (docs/structured.md, stage 2).

A component such as :func:`~generator.components.beam.add_beam` records its
energies with :meth:`Model.add_instance` and passes :func:`local_builder`'s
callable.  Called, it builds the same component again on a scratch model
whose frame rates are the symbols ``w`` and whose per-instance arguments
(parameters, root, axes, section, ...) are symbols ``pi``; their values for
this instance are ``pi_value``.  Two instances that differ only in these
values then have the same local form, and the structured path
(:mod:`generator.core.structured`) emits it once.
"""
import dataclasses

import casadi as ca
import numpy as np

from ..core.declarations import LocalForm
from ..core.errors import ModelDefinitionError
from ..core.kinematics import Frame
from ..core.model import Model
from ..core.structured import with_rates


#: The name every local build gets (symbol names enter the serialized
#: function, which decides what instances share).
LOCAL_NAME = "instance"


def _is_value(v):
    return isinstance(v, (ca.SX, ca.DM, float, int)) and not isinstance(v, bool)


def _symbolize(key, value, syms, vals):
    """``value`` with its numbers and expressions replaced by new symbols
    (appended to ``syms``, their values to ``vals``); ``None`` and
    non-numeric entries (shape profiles) stay."""
    if value is None:
        return None
    if dataclasses.is_dataclass(value):
        new = {f.name: _symbolize(f"{key}_{f.name}", getattr(value, f.name), syms, vals)
               for f in dataclasses.fields(value)}
        return dataclasses.replace(value, **new)
    if isinstance(value, (list, tuple)) and all(_is_value(e) for e in value):
        return ca.vertcat(*[_symbolize(f"{key}{k}", e, syms, vals) for k, e in enumerate(value)])
    if not _is_value(value):
        return value
    v = ca.SX(value)
    s = ca.SX.sym(key, *v.shape)
    syms.append(ca.vec(s))
    vals.append(ca.vec(v))
    return s


def own_coordinates(m, since):
    """``(eta, eta_dot)``: the Lagrange coordinates and speeds declared on
    ``m`` after the first ``since`` (a component's own)."""
    new = m.lagrange_coordinates[since:]
    return ca.vertcat(*[q for q, _ in new]), ca.vertcat(*[v for _, v in new])


def local_builder(m, frame, build, args, fixed, axes=None):
    """A callable returning the :class:`~generator.core.declarations.LocalForm` of
    ``build(scratch, Frame(w), LOCAL_NAME, **args, **fixed)`` with ``args`` made
    symbolic, or ``None`` when the component cannot be shared: a frame that
    translates (``frame.v``) or axes that vary in time.  ``fixed``: the build
    options (mode counts, shape family, switches), the same for every
    instance of a type.  ``axes``: the component's axes ``C_BA`` in its
    frame, for a component that enters its frame only through ``C_BA^T w``
    and ``C_BA^T root`` (beams, plates): the local form is then built in its
    own axes (``axes`` identity, ``root`` rotated, :attr:`LocalForm.C` =
    ``axes``), so that it holds no rotation and instances along different
    axes share it.

    An argument that varies in time (a deploying length, its rate, the
    stowed mass) or with the hub's coordinates (a gravity-gradient field) is
    a symbol of ``pi`` like any other; its rate is one more entry of ``pi``
    (:func:`~generator.core.structured.with_rates`), so that the per-type
    time derivative ``d/dt|_a`` of the local equations holds
    ``dL/dpi . pi_dot`` (Modi et al. 1983 sec. 4.2: the deploying appendages
    share one function)."""
    if frame.v is not None or (axes is not None and ca.depends_on(ca.SX(axes), m.t)):
        return None
    if axes is not None:
        args = dict(args, axes=None, root=ca.mtimes(ca.SX(axes).T, ca.SX(args["root"])))
        for key in ("gravity", "mass_centre"):
            if args.get(key) is not None:
                args[key] = args[key].in_axes(axes)

    def local():
        scratch = Model("scratch", "one component in local symbols")
        w = ca.SX.sym("w", 3)
        syms, vals = [], []
        sym_args = {k: _symbolize(k, v, syms, vals) for k, v in args.items()}
        build(scratch, Frame(w, name=frame.name), LOCAL_NAME, **sym_args, **fixed)
        terms, _ = scratch.instances
        term = terms[-1]
        pi = ca.vertcat(*syms) if syms else ca.SX(0, 1)
        pi_value = ca.vertcat(*vals) if vals else ca.SX(0, 1)
        shares = [] if term.z is None else [term.z]
        ends = list(np.cumsum([0] + [a.numel() for a in syms]))
        pi, pi_value, pi_dot = with_rates(m, pi, pi_value, ca.vertcat(term.T, *shares), list(zip(ends[:-1], ends[1:])))
        return LocalForm(term.T, term.V, term.R, w, term.eta, term.eta_dot, scratch.t, pi, pi_value,
                         None if axes is None else ca.SX(axes), pi_dot, term.z, term.y)
    return local


def mass_centre_terms(name, frame, shift, elements, T, V):
    """``(T, V, shares)``: the energies of the component ``name`` with its
    terms of the shifting mass centre ``shift`` (a
    :class:`~generator.components.deploy.MassCentreShift`, or None) and the
    keyword arguments ``z``, ``y`` of :meth:`Model.add_instance`."""
    if shift is None:
        return T, V, {}
    if any(a is not None and not ca.SX(a).is_zero() for a in (frame.r, frame.v)):
        raise ModelDefinitionError(f"component {name!r}: mass_centre= needs a frame at the reference point O_r "
                                   "that does not translate")
    Tm, Vm, z, y = shift.terms(frame.w, elements)
    return T + Tm, V + Vm, dict(z=z, y=y)
