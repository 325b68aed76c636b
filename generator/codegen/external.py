"""``<variant>_external.c``: the public C API re-exported in CasADi's
external-function calling convention, so that ``casadi.external()`` loads it.

``make -C <variant> casadi`` builds ``build/lib<variant>_casadi.so`` from
every unit with ``-Dcasadi_int="long long int"`` (CasADi's own integer type).
That library holds, for each public function ``<v>_<name>``, the wrapper
``<v>_external_<name>``: the same inputs (``t`` a 1 x 1 input), the same
outputs, and one more output ``status``, the function's flexgen status as a
double (0 = FLEXGEN_OK), instead of raw LDL^T pivots.  A wrapper always
returns 0 to CasADi (so a non-OK status is data, not an exception); a NULL
input (CasADi's "all zeros") is passed as zeros.  ``rhs`` also gets
``fwd1_`` and ``adj1_`` companions (from ``<v>_jvp`` and ``<v>_vjp``), the
forward and reverse derivatives CasADi looks for, so that expressions built
on it can be differentiated.  The raw CasADi functions ``<v>_casadi_<name>``
(with pivots) are in the same library.
"""
from dataclasses import dataclass, field


@dataclass
class Port:
    """One input or output of a wrapper, with its CasADi sparsity."""
    name: str
    rows: int
    cols: int = 1
    ccs: dict = None        # compressed-column pattern {colind, row} (None: dense)
    sp: str = ""            # the C name of its sparsity array (context())

    def sparsity(self):
        """CasADi's compact sparsity array: ``[rows, cols, 1]`` for a dense
        block, else ``[rows, cols, colind..., row...]``."""
        if self.ccs is None:
            return [self.rows, self.cols, 1]
        return [self.rows, self.cols] + list(self.ccs["colind"]) + list(self.ccs["row"])

    @property
    def numel(self):
        return self.rows * self.cols


@dataclass
class Wrapper:
    """One ``<v>_external_<name>`` function."""
    name: str               # the C symbol
    public: str             # the public _w function it calls
    inputs: list            # [Port]
    outputs: list           # [Port] (the last is status)
    call: list = field(default_factory=list)   # C argument expressions of the public call
    kind: str = "generic"   # "generic" | "check_params"


def _ports(info):
    """Argument name -> Port of the public API of ``info``."""
    nx, nu, np_, nv, nz, ny = info.nx, info.nu, info.np, info.nv, info.nz, info.ny
    P = {"t": Port("t", 1), "x": Port("x", nx), "u": Port("u", nu), "p": Port("p", np_),
         "dx": Port("dx", nx), "du": Port("du", nu), "dp": Port("dp", np_),
         "xdot_bar": Port("xdot_bar", nx), "z": Port("z", nz), "xdot": Port("xdot", nx),
         "dxdot": Port("dxdot", nx), "x_bar": Port("x_bar", nx), "u_bar": Port("u_bar", nu),
         "p_bar": Port("p_bar", np_), "M": Port("M", nv, nv), "f": Port("f", nv),
         "e": Port("e", 4), "h_inertial": Port("h_inertial", 3), "y": Port("y", ny),
         "res": Port("res", nx + nz), "c": Port("c", nz), "x0": Port("x0", nx),
         "u0": Port("u0", nu), "A": Port("A", nx, nx), "B": Port("B", nx, nu),
         "bad_index": Port("bad_index", 1)}
    for w, n in (("x", nx), ("u", nu), ("p", np_)):
        P["dfd" + w] = Port("dfd" + w, nx, n, info.ccs[w] if info.mode == "sparse" else None)
    return P


def describe(info):
    """The wrappers of every public function of ``info``, in header order."""
    P = _ports(info)
    out = []
    for fn in info.fns:
        ins = [P[a.name] for a in fn.args if not a.out]
        outs = [P[a.name] for a in fn.args if a.out] + [Port("status", 1)]
        call = []
        k_in = k_out = 0
        for a in fn.args:
            if a.out:
                call.append("&bad" if a.name == "bad_index" else f"res[{k_out}]")
                k_out += 1
            else:
                call.append(f"in{k_in}" if a.name != "t" else "t")
                k_in += 1
        out.append(Wrapper(f"{info.v}_external_{fn.name}", f"{info.v}_{fn.name}_w", ins, outs,
                           call, "check_params" if fn.name == "check_params" else "generic"))
    return out


def zeros_size(wrappers):
    """Doubles of zeros a wrapper may substitute for NULL inputs."""
    return max([1] + [p.numel for w in wrappers for p in w.inputs])


def rhs_ports(info):
    """The ports of ``fwd1_<v>_external_rhs`` and ``adj1_<v>_external_rhs``
    (CasADi's layout: nominal inputs, nominal outputs, then the seeds)."""
    P = _ports(info)
    base = [P[n] for n in ("t", "x", "u", "p")]
    nom = [Port("out_xdot", info.nx), Port("out_status", 1)]
    return {"fwd_in": base + nom + [Port("fwd_" + p.name, p.rows) for p in base],
            "fwd_out": [Port("fwd_xdot", info.nx), Port("fwd_status", 1)],
            "adj_in": base + nom + [Port("adj_xdot", info.nx), Port("adj_status", 1)],
            "adj_out": [Port("adj_" + p.name, p.rows) for p in base]}


def _name_sparsities(v, groups):
    """Give every Port of ``groups`` (lists of Ports) the name ``sp`` of its
    sparsity array, one array per distinct pattern; returns [(name, array)]."""
    table = {}
    for ports in groups:
        for port in ports:
            key = tuple(port.sparsity())
            if key not in table:
                table[key] = f"{v}_ext_s{len(table)}"
            port.sp = table[key]
    return [(name, list(key)) for key, name in table.items()]


def context(info):
    """The template context of ``external.c.j2``: the wrappers, the
    derivative functions of rhs (``interfaces``: [(symbol, inputs,
    outputs)]) and the shared sparsity arrays."""
    wrappers = describe(info)
    r = rhs_ports(info)
    v = info.v
    interfaces = [(w.name, w.inputs, w.outputs) for w in wrappers] + [
        (f"fwd1_{v}_external_rhs", r["fwd_in"], r["fwd_out"]),
        (f"adj1_{v}_external_rhs", r["adj_in"], r["adj_out"])]
    sparsities = _name_sparsities(v, [g for _, i_, o in interfaces for g in (i_, o)])
    return {"wrappers": wrappers, "ext_zeros": zeros_size(wrappers), "interfaces": interfaces,
            "sparsities": sparsities}
