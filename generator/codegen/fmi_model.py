"""The model description of an FMU, for FMI 2.0 and 3.0 alike: variables,
value references, units with their BaseUnit, and ``<ModelStructure>`` with
the dependencies from the Jacobian's sparsity (:func:`fmu_derivatives.structure`).

Value references: time 0, states 1.., derivatives, parameters, inputs,
outputs, then ``cs_max_step``.  FMI 2 lists ModelStructure entries by
ScalarVariable index (1-based position), FMI 3 by value reference; a
:class:`Var` carries both.

Knowns of the dependencies (FMI 2.0 sec. 2.2.8, FMI 3.0 sec. 2.4.8):

* Outputs and Derivatives: inputs, continuous states and time; FMI 3 adds
  the parameters (FMI 2 does not list them: they are fixed between events);
* InitialUnknowns: inputs, variables with initial="exact" (the parameters
  and cs_max_step) and time.  The states are initial="approx" unknowns:
  "computed unless set" (:data:`START_RULE`), their derivatives and the
  outputs follow them.
"""
from dataclasses import dataclass, field

from . import units
from .fmu_derivatives import structure

#: How the FMU chooses its initial states: in the modelDescription and the docs.
START_RULE = ("initial state: the operating point for the parameters in force when "
              "initialization ends (x0 of the C operating_point, at t = 0), unless the importer "
              "set this state before then, in which case its value is kept")


@dataclass
class Var:
    """One model variable of the FMU."""
    name: str
    vr: int
    kind: str                  # time, state, der, param, input, output, step
    causality: str
    variability: str
    unit: str = ""
    description: str = ""
    initial: str = None
    start: str = None
    min: str = None
    derivative_of: "Var" = None
    index: int = 0             # FMI 2 ScalarVariable index (1-based)


@dataclass
class Unknown:
    """An entry of ModelStructure with the knowns it depends on."""
    var: Var
    deps: list = field(default_factory=list)


def _num(v):
    return repr(float(v))


def _deriv_unit(u):
    """The unit of the time derivative of a quantity in ``u``."""
    return "1/s" if u in ("", "1") else f"{u}/s"


def value_references(info):
    """name -> first value reference of each block."""
    vr = {"time": 0, "x": 1, "dx": 1 + info.nx, "p": 1 + 2 * info.nx}
    vr["u"] = vr["p"] + info.np
    vr["y"] = vr["u"] + info.nu
    vr["step"] = vr["y"] + info.ny
    return vr


def time_name(model):
    """The name of the independent variable: ``time``, or ``time_``, ``time__``,
    ... if the model has a variable of that name (rigid_libration's output
    ``time``, the orbit's time of a true-anomaly model)."""
    taken = set(model.state_names) | set(model.input_names) | set(model.param_names) | set(
        model.output_names)
    name = "time"
    while name in taken:
        name += "_"
    return name


def variables(model, info, p, x0, u0, cs_max_step):
    """Every :class:`Var`, in the order of ModelVariables."""
    vr = value_references(info)
    out = [Var(time_name(model), 0, "time", "independent", "continuous", "s", "simulation time")]
    states = list(model.coords) + list(model.speeds)
    for k, s in enumerate(states):
        out.append(Var(s.name, vr["x"] + k, "state", "local", "continuous", s.unit,
                       f"{s.doc} ({START_RULE})", initial="approx", start=_num(x0[k])))
    for k, s in enumerate(states):
        out.append(Var(f"der({s.name})", vr["dx"] + k, "der", "local", "continuous",
                       _deriv_unit(s.unit), f"time derivative of {s.name}",
                       derivative_of=out[1 + k]))
    for k, prm in enumerate(model.params):
        out.append(Var(prm.name, vr["p"] + k, "param", "parameter", "tunable", prm.unit,
                       f"{prm.doc} (domain {prm.domain})", initial="exact", start=_num(p[k]),
                       min="0" if prm.domain in (">0", ">=0") else None))
    for k, s in enumerate(model.inputs):
        out.append(Var(s.name, vr["u"] + k, "input", "input", "continuous", s.unit, s.doc,
                       start=_num(u0[k])))
    for k, (s, _) in enumerate(model.outputs):
        out.append(Var(s.name, vr["y"] + k, "output", "output", "continuous", s.unit, s.doc))
    out.append(Var("cs_max_step", vr["step"], "step", "parameter", "fixed", "s",
                   "Co-Simulation: largest internal RK4 step (fixed before initialization)",
                   initial="exact", start=_num(cs_max_step)))
    for k, v in enumerate(out):
        v.index = k + 1
    return out


def unit_definitions(var):
    """``[(unit, BaseUnit attributes or None)]`` of every unit used."""
    names = sorted({v.unit for v in var if v.unit})
    return [(u, units.base_unit_attrs(u)) for u in names]


def _deps(row_blocks):
    """The Vars of the knowns whose pattern entry is set: ``row_blocks`` is
    ``[(boolean row, [Var])]``."""
    out = []
    for row, vars_ in row_blocks:
        out += [v for flag, v in zip(row, vars_) if flag]
    return out


def model_structure(eq, var, fmi_version):
    """``(outputs, derivatives, initial_unknowns)``: lists of :class:`Unknown`
    with the knowns of the module docstring, ordered by index."""
    S = structure(eq)
    by = {k: [v for v in var if v.kind == k] for k in ("time", "state", "der", "param", "input",
                                                      "output", "step")}
    T, X, U, P = by["time"], by["state"], by["input"], by["param"]
    with_p = fmi_version >= 3
    outputs = [Unknown(y, _deps([([S["yt"][k]], T), (S["yx"][k], X), (S["yu"][k], U)]
                                + ([(S["yp"][k], P)] if with_p else [])))
               for k, y in enumerate(by["output"])]
    derivatives = [Unknown(d, _deps([([S["ft"][k]], T), (S["fx"][k], X), (S["fu"][k], U)]
                                    + ([(S["fp"][k], P)] if with_p else [])))
                   for k, d in enumerate(by["der"])]
    init = [Unknown(x, _deps([(S["x0p"][k], P)])) for k, x in enumerate(X)]
    init += [Unknown(d, _deps([([S["ft"][k]], T), (S["fp_init"][k], P), (S["fu"][k], U)]))
             for k, d in enumerate(by["der"])]
    init += [Unknown(y, _deps([([S["yt"][k]], T), (S["yp_init"][k], P), (S["yu"][k], U)]))
             for k, y in enumerate(by["output"])]
    for u_ in outputs + derivatives + init:
        u_.deps.sort(key=lambda v: v.index)
    init.sort(key=lambda u_: u_.var.index)
    return outputs, derivatives, init


def describe(model, info, p, x0, u0, cs_max_step, fmi_version=2):
    """The template context of modelDescription.xml and of the FMU's C."""
    var = variables(model, info, p, x0, u0, cs_max_step)
    outputs, derivatives, init = model_structure(model.equations(), var, fmi_version)
    return dict(vr=value_references(info), variables=var, units=unit_definitions(var),
                outputs=outputs, derivatives=derivatives, initial_unknowns=init,
                start={"x": list(x0), "u": list(u0), "p": list(p), "step": cs_max_step},
                start_rule=START_RULE, fmi_version=fmi_version)
