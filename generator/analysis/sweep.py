"""Parameter sweeps of the linearization: eigenvalues, stability verdict and
nutation decay time on a grid, a CSV table and a stability-map PNG.

``python -m generator sweep MODEL [--option N=V]... [--set N=V]...
--vary NAME=start:stop:n[:log] [--vary ...] --output FILE.csv
[--plot FILE.png] [--x COLUMN] [--y COLUMN] [--steps N]``

The grid is the Cartesian product of the ``--vary`` axes (first axis
slowest).  Every point is evaluated with one CasADi ``map`` of the model's
linearization Function of (t, p) per chunk of points and batched numpy
eigenvalues (:class:`generator.analysis.nutation.BatchLinearization`), so a 200x200
grid of a dual-spin model takes minutes.  Models that declare their
nutation (``model.nutation``) get the nutation eigenvalue by continuity
from the rigid, undamped case and its decay time -1/Re; models that
declare ``model.derived_columns`` (name -> expression of the parameters,
e.g. ``R_ratio`` of ``dual_spin``) get those columns, so maps can be drawn
in derived coordinates (``--x R_ratio``).  Varying a structural parameter
rebuilds the model once per distinct value.

CSV columns: the varied parameters, the derived columns, ``valid`` (the
point is inside every parameter domain, satisfies the model's parameter
conditions and has a finite linearization), ``reason`` (why not, else
empty), ``verdict`` (asymptotically_stable |
marginal | unstable | invalid), ``n_unstable``, ``max_real`` (largest real
part of the non-structural eigenvalues), ``nutation_re``, ``nutation_im``,
``decay_time``, ``ambiguity`` (nutation identification, near 1 = doubtful),
then ``ev<k>_re``, ``ev<k>_im`` for all eigenvalues sorted by (re, im).
"""
import csv
import io
import itertools
import math

import numpy as np

from . import nutation as nut
from ..core import budget
from ..core.declarations import finite_number, integer
from ..core.errors import DomainError, FlexgenError, UnknownNameError, ValueTypeError
from .eigen import _match, analyse, kinematic_eigenvalues

#: Most points of a sweep grid.
MAX_POINTS = 250_000
#: Most points of one axis.
MAX_AXIS = 100_000
#: Most memory of the eigenvalue table (and the A matrices of a chunk).
MAX_BYTES = 2 * 2**30
#: Most homotopy steps of the nutation tracking.
MAX_STEPS = 1000


def parse_vary(spec):
    """``NAME=start:stop:n`` (linear) or ``NAME=start:stop:n:log`` (geometric)
    -> ``(name, values)``; start and stop finite, 1 <= n <= :data:`MAX_AXIS`."""
    if not isinstance(spec, str) or "=" not in spec:
        raise ValueTypeError(f"--vary {spec!r} must be NAME=start:stop:n[:log]")
    name, rng = (s.strip() for s in spec.split("=", 1))
    parts = rng.split(":")
    if len(parts) not in (3, 4) or (len(parts) == 4 and parts[3] not in ("lin", "log")):
        raise ValueTypeError(f"--vary {name}={rng!r}: use start:stop:n or start:stop:n:log")
    try:
        a, b, n = float(parts[0]), float(parts[1]), int(parts[2])
    except ValueError:
        raise ValueTypeError(f"--vary {name}={rng!r}: start and stop need numbers, n an integer") from None
    a = finite_number(a, f"--vary {name}: start")
    b = finite_number(b, f"--vary {name}: stop")
    if not 1 <= n <= MAX_AXIS:
        raise DomainError(f"--vary {name}: n must be >= 1 and <= {MAX_AXIS:,} (the number of points), got {n}")
    if len(parts) == 4 and parts[3] == "log":
        if not (a > 0 and b > 0):
            raise DomainError(f"--vary {name}: a log axis needs start, stop > 0")
        return name, np.geomspace(a, b, n)
    return name, np.linspace(a, b, n)


class SweepResult:
    """Columns (name -> 1-D array, one entry per grid point), the grid
    ``shape`` and the varied ``axes`` [(name, values)]."""

    def __init__(self, model, axes, columns, shape, eig):
        self.model, self.axes, self.columns, self.shape, self.eig = model, axes, columns, shape, eig

    def column(self, name):
        if name not in self.columns:
            raise UnknownNameError("sweep column", name, list(self.columns), self.model)
        return self.columns[name]

    def grid(self, name):
        return np.asarray(self.column(name)).reshape(self.shape)

    def csv_text(self):
        buf = io.StringIO()
        w = csv.writer(buf, lineterminator="\n")
        names = list(self.columns)
        nev = self.eig.shape[1]
        w.writerow(names + [f"ev{k}_{p}" for k in range(nev) for p in ("re", "im")])
        for i in range(self.eig.shape[0]):
            row = [_fmt(self.columns[n][i]) for n in names]
            row += [_fmt(v) for z in self.eig[i] for v in (z.real, z.imag)]
            w.writerow(row)
        return buf.getvalue()


def _fmt(v):
    if isinstance(v, (str, np.str_)):
        return str(v)
    if isinstance(v, (bool, np.bool_)):
        return "1" if v else "0"
    v = float(v)
    if math.isnan(v):
        return "nan"
    if math.isinf(v):
        return "inf" if v > 0 else "-inf"
    return repr(v + 0.0)


def check_grid(model, axes, fixed=None, steps=nut.STEPS, chunk=1024):
    """Everything :func:`run` is given, checked before any work: axes
    [(name, finite values)] of known, distinct parameters, at most
    :data:`MAX_POINTS` points in all and :data:`MAX_BYTES` of eigenvalues,
    finite ``fixed`` values, ``steps`` and ``chunk`` bounded integers.
    Returns ``(names, fixed)``."""
    if isinstance(axes, (str, bytes)) or not hasattr(axes, "__iter__") or not axes:
        raise ValueTypeError(f"axes must be a non-empty list of (parameter name, values), got {axes!r}")
    axes = list(axes)
    for ax in axes:
        if not (isinstance(ax, (tuple, list)) and len(ax) == 2 and isinstance(ax[0], str)):
            raise ValueTypeError(f"a sweep axis must be (parameter name, values), got {ax!r}")
        vals = np.atleast_1d(np.asarray(ax[1], dtype=object))
        if vals.size < 1:
            raise DomainError(f"sweep axis {ax[0]!r} has no values")
        for v in vals:
            finite_number(v, f"a value of sweep axis {ax[0]!r}")
    names = [a[0] for a in axes]
    if len(set(names)) != len(names):
        raise ValueTypeError(f"a parameter is varied twice: {names}")
    if fixed is not None and not isinstance(fixed, dict):
        raise ValueTypeError(f"fixed parameter values must be a dict name -> number, got {fixed!r}")
    fixed = dict(fixed or {})
    for k, v in fixed.items():
        finite_number(v, f"parameter {k!r}")
    known = set(model.param_names) | {p.name for p in model.structurals}
    for n in list(names) + list(fixed):
        if n not in known:
            raise UnknownNameError("parameter", n, sorted(known), model.name)
    npts = math.prod(len(np.atleast_1d(a[1])) for a in axes)
    if npts > MAX_POINTS:
        raise DomainError(f"the sweep grid has {npts:,} points, at most {MAX_POINTS:,} allowed")
    nx = len(model.state_names)
    if npts * nx * 16 * 4 > MAX_BYTES:
        raise DomainError(f"the sweep grid of {npts:,} points x {nx} eigenvalues needs about "
                          f"{npts * nx * 64 / 2**30:.1f} GiB, at most {MAX_BYTES / 2**30:.0f} GiB allowed")
    integer(steps, "the number of homotopy steps (--steps)", ge=1, le=MAX_STEPS)
    integer(chunk, "the chunk size", ge=1, le=1_000_000)
    return names, fixed


def run(model, axes, fixed=None, steps=nut.STEPS, chunk=1024):
    """Evaluate ``model`` on the grid of ``axes`` ([(name, values)]) with the
    other parameters at their defaults overridden by ``fixed``.  Returns a
    :class:`SweepResult`.  A point outside a parameter's domain, violating a
    model condition or with a non-finite linearization is kept as a row with
    ``valid`` = 0, verdict ``invalid`` and the ``reason``."""
    names, fixed = check_grid(model, axes, fixed, steps, chunk)
    axes = [(n, np.atleast_1d(np.asarray(v, float))) for n, v in axes]
    structural = {p.name: p for p in model.structurals}
    shape = tuple(len(v) for _, v in axes)
    points = list(itertools.product(*[list(v) for _, v in axes]))
    N = len(points)
    groups, reasons = {}, [""] * N
    for i, pt in enumerate(points):
        params = dict(fixed, **dict(zip(names, pt)))
        reasons[i] = _domain_reason(model, params)
        skey = () if reasons[i] else tuple(sorted((k, float(v)) for k, v in params.items() if k in structural))
        groups.setdefault(skey, []).append((i, {k: v for k, v in params.items() if k not in structural}))
    cols = {n: np.array([pt[j] for pt in points], float) for j, n in enumerate(names)}
    out, eig = {}, None
    with budget.phase(f"sweeping {model.name} over {N} points"):
        for skey, rows in groups.items():
            why = [reasons[r[0]] for r in rows]
            try:
                mdl = model.rebuilt_for(dict(skey))[0] if skey else model
            except FlexgenError as exc:         # these structural values do not build: invalid rows
                mdl, why = model, [str(exc)] * len(rows)
                rows = [(i, {k: v for k, v in prm.items() if k in model.param_names}) for i, prm in rows]
            res = _evaluate(mdl, [r[1] for r in rows], steps, chunk, why)
            idx = np.array([r[0] for r in rows])
            if eig is None or res["eig"].shape[1] > eig.shape[1]:
                eig = _widen(eig, N, res["eig"].shape[1])
            eig[idx, :res["eig"].shape[1]] = res["eig"]
            for k, v in res["cols"].items():
                if k not in out:
                    out[k] = np.empty(N, dtype=v.dtype) if v.dtype != object else np.full(N, "", dtype=object)
                out[k][idx] = v
    cols.update({k: v for k, v in out.items() if k not in cols})
    return SweepResult(model.name, axes, cols, shape, eig)


def _widen(eig, N, width):
    """The eigenvalue table grown to ``width`` columns (NaN filled)."""
    new = np.full((N, width), np.nan + 0j)
    if eig is not None:
        new[:, :eig.shape[1]] = eig
    return new


def _domain_reason(model, params):
    """Why ``params`` is outside the declared domains ("" when inside)."""
    built = {p.name: p for p in model.structurals}
    for k, v in params.items():
        try:
            (built[k] if k in built else model.param(k)).check(v)
        except DomainError as exc:
            return str(exc)
    return ""


def _evaluate(model, params_list, steps, chunk, reasons):
    """Columns and eigenvalues of the points of one structural group; rows
    with a ``reason`` (or failing a condition, or with a non-finite
    linearization) are invalid and get no eigenvalues."""
    batch = nut.BatchLinearization(model, chunk=chunk)
    P = nut._param_matrix(model, params_list)
    reasons = np.array(reasons, dtype=object)
    cols = {}
    derived = getattr(model, "derived_columns", None) or {}
    if derived:
        import casadi as ca
        f = ca.Function("flexgen_derived", [model.p], [ca.vertcat(*derived.values())])
        with np.errstate(all="ignore"):
            vals = np.array(f.map(P.shape[0])(P.T), float).reshape(len(derived), -1)
        for k, name in enumerate(derived):
            cols[name] = vals[k]
    ok = reasons == ""
    if batch.n_conds and np.any(ok):
        g = batch.conditions(P[ok])
        docs = [d for _, d in model.conditions]
        for j, i in enumerate(np.flatnonzero(ok)):
            bad = [docs[c] for c in range(len(docs)) if not g[j, c] >= 0]
            if bad:
                reasons[i] = f"parameters violate: {bad[0]}"
    ok = reasons == ""
    ev = np.full((P.shape[0], batch.nx), np.nan + 0j)
    if np.any(ok):
        A = batch.A(P[ok])
        finite = np.all(np.isfinite(A.reshape(A.shape[0], -1)), axis=1)
        for j, i in enumerate(np.flatnonzero(ok)):
            if not finite[j]:
                reasons[i] = "the linearization is not finite at these parameters"
        good = np.flatnonzero(ok)[finite]
        if good.size:
            ev[good] = _sorted_eigenvalues(A[finite])
        ok = reasons == ""
    rates = batch.rates(P)
    kin = _kinematic(model, batch, P, ok)
    verdict, nun, maxre = [], np.zeros(P.shape[0], int), np.full(P.shape[0], np.nan)
    for i in range(P.shape[0]):
        if not ok[i]:
            verdict.append("invalid")
            continue
        an = analyse(ev[i], list(rates[i]), kin.get(i, ()))
        verdict.append(an["verdict"])
        phys = ev[i][~structural_mask(ev[i], rates[i], an["tolerance"], kin.get(i, ()))]
        nun[i] = int(np.sum(phys.real > an["tolerance"]))
        maxre[i] = float(np.max(phys.real)) if phys.size else np.nan
    cols["valid"] = ok.copy()
    cols["reason"] = reasons
    cols["verdict"] = np.array(verdict, dtype=object)
    cols["n_unstable"] = nun
    cols["max_real"] = maxre
    if getattr(model, "nutation", None) is not None:
        lam, amb = _track(batch, model, P, ok, steps)
        cols["nutation_re"], cols["nutation_im"] = lam.real, lam.imag
        cols["decay_time"] = nut.decay_time(lam)
        cols["ambiguity"] = amb
    return {"eig": ev, "cols": cols}


def _sorted_eigenvalues(A):
    """Eigenvalues of a stack of matrices, each row sorted by (re, im)."""
    ev = np.linalg.eigvals(A)
    order = np.lexsort((np.round(ev.imag, 12), np.round(ev.real, 12)), axis=-1)
    return np.take_along_axis(ev, order, axis=-1)


def _kinematic(model, batch, P, ok):
    """Row -> kinematic eigenvalues (attitude kinematics) for body-rate models."""
    if not model.attitudes or model.constraints or not np.any(ok):
        return {}
    nv = len(model.speeds)
    idx = np.flatnonzero(ok)
    A = batch.A(P[idx])
    C = np.eye(batch.nx)[batch.nx - nv:]
    return {i: kinematic_eigenvalues(A[j], C) for j, i in enumerate(idx)}


def _track(batch, model, P, ok, steps):
    """Nutation eigenvalue and ambiguity of the valid rows (NaN elsewhere)."""
    lam = np.full(P.shape[0], complex(np.nan, np.nan))
    amb = np.full(P.shape[0], np.nan)
    idx = np.flatnonzero(ok)
    if not idx.size:
        return lam, amb
    hom = nut.Homotopy(model)
    try:
        lam[idx], amb[idx] = nut.track(batch, hom, P[idx], steps)
    except np.linalg.LinAlgError:           # a non-finite matrix on some row's path: row by row
        for i in idx:
            try:
                li, ai = nut.track(batch, hom, P[i:i + 1], steps)
                lam[i], amb[i] = li[0], ai[0]
            except np.linalg.LinAlgError:
                pass
    return lam, amb


def structural_mask(ev, rates, tol, kinematic=()):
    """The eigenvalues :func:`generator.analysis.eigen.analyse` sets aside: zeros,
    +-i*rate for the declared kinematic rates and the ``kinematic``
    eigenvalues (same rule, same tolerance)."""
    ev = np.asarray(ev, complex)
    mask = np.abs(ev) <= tol
    for r in rates:
        if r != 0:
            mask |= (np.abs(ev.real) <= tol) & (np.abs(np.abs(ev.imag) - abs(r)) <= tol)
    return mask | _match(ev, kinematic, np.zeros(ev.size, bool), tol)


# ---------------------------------------------------------------------------
def plot(result, path, x=None, y=None, title=None):
    """Stability map (two axes) or decay-time curve (one axis) as a PNG."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.colors import LogNorm, ListedColormap

    names = [a[0] for a in result.axes]
    x = x or names[0]
    fig, ax = plt.subplots(figsize=(6.4, 4.8), dpi=120)
    verdict = np.asarray(result.column("verdict"))
    has_tau = "decay_time" in result.columns
    if len(result.shape) == 1 or (y is None and len(names) == 1):
        X = np.asarray(result.column(x), float)
        if has_tau:
            tau = np.asarray(result.column("decay_time"), float)
            st = verdict == "asymptotically_stable"
            ax.semilogy(X[st], tau[st], "o-", ms=3, label="nutation decay time (stable)")
            un = verdict == "unstable"
            if np.any(un):
                ax.semilogy(X[un], np.abs(tau[un]), "x", color="tab:red", ms=4,
                            label="|growth time| (unstable)")
            ax.set_ylabel("decay time -1/Re(lambda_nut) [s]")
            if np.any(st) or np.any(un):
                ax.legend(loc="best", fontsize=8)
        else:
            ax.plot(X, result.column("max_real"), "o-", ms=3)
            ax.set_ylabel("largest real part [1/s]")
        ax.set_xlabel(x)
    else:
        y = y or names[1]
        X, Y = result.grid(x).astype(float), result.grid(y).astype(float)
        V = verdict.reshape(result.shape)
        logy = _is_log(result, y)
        logx = _is_log(result, x)
        if has_tau:
            tau = result.grid("decay_time").astype(float)
            Z = np.where(V == "asymptotically_stable", tau, np.nan)
            good = Z[np.isfinite(Z) & (Z > 0)]
            norm = LogNorm(vmin=good.min(), vmax=good.max()) if good.size and good.min() < good.max() else None
            pc = ax.pcolormesh(X, Y, np.ma.masked_invalid(Z), shading="nearest", cmap="viridis_r", norm=norm)
            fig.colorbar(pc, ax=ax, label="nutation decay time [s]")
        U = np.where(V == "unstable", 1.0, np.nan)
        ax.pcolormesh(X, Y, np.ma.masked_invalid(U), shading="nearest",
                      cmap=ListedColormap(["#d9d9d9"]), vmin=0, vmax=1)
        S = (V == "asymptotically_stable").astype(float)
        if 0 < S.sum() < S.size:
            ax.contour(X, Y, S, levels=[0.5], colors="k", linewidths=1.0)
        ax.set_xlabel(x)
        ax.set_ylabel(y)
        if logy:
            ax.set_yscale("log")
        if logx:
            ax.set_xscale("log")
        ax.text(0.01, 0.01, "grey: unstable; black line: stability boundary", transform=ax.transAxes,
                fontsize=7, va="bottom")
    ax.set_title(title or f"{result.model}: stability map", fontsize=10)
    fig.tight_layout()
    from ..core.fileio import write_bytes
    buf = io.BytesIO()
    fig.savefig(buf, format="png")
    plt.close(fig)
    write_bytes(path, buf.getvalue())
    return path


def _is_log(result, name):
    for n, v in result.axes:
        if n == name and len(v) > 2 and np.all(v > 0):
            r = v[1:] / v[:-1]
            return bool(np.allclose(r, r[0]) and not np.allclose(np.diff(v), np.diff(v)[0]))
    return False
