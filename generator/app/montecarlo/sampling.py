"""Distributions of a campaign spec and the samples drawn from them.

Every dispersed value is the inverse CDF of its distribution at a uniform
number ``u`` in (0, 1); the sampling scheme chooses the ``u``:

* ``random``: each (run, name) has its own stream, a PCG64 generator seeded
  with ``SeedSequence([seed, run, *key(name)])`` (``key``: the first 16
  bytes of sha256(name) as four 32-bit words).  A run's value of a name
  depends on nothing else, so adding, removing or reordering dispersed
  names, or changing ``runs``, leaves every other sample unchanged.
* ``lhs``: a Latin hypercube, built one name at a time (which is what a
  Latin hypercube is: independent stratifications per dimension): the
  stratum of run ``r`` is ``perm[r]`` of a permutation of ``range(runs)``
  drawn from the name's own stream, jittered by the (run, name) uniform.
  Adding a name leaves the others unchanged; changing ``runs`` does not.
* ``sobol``: the unscrambled Sobol' sequence of ``scipy.stats.qmc`` (30
  bits), one dimension per dispersed scalar in the order of the spec
  (``[parameters]``, ``[init]``, ``[init_delta]``, then each ``[[correlated]]``
  block), each randomized by a digital shift (XOR) from the name's own
  stream, which keeps the net's stratification.  A name's points depend on
  its position: append new names to keep the others' samples.

Correlated blocks are multivariate normal: ``x = mean + L z`` with
``L L^T = covariance`` (Cholesky) and ``z_i`` the standard normal inverse
CDF of name i's uniform.
"""
from dataclasses import dataclass, field
import hashlib
import math
import warnings

import numpy as np
from scipy import special, stats

SCHEMES = ("random", "lhs", "sobol")
KINDS = ("normal", "truncnormal", "uniform", "lognormal", "choice")
SOBOL_BITS = 30


class DistributionError(ValueError):
    """A distribution table that cannot be used (the spec turns it into a SpecError)."""


def _num(d, key, required=True, default=None):
    """``d[key]`` as a float, or a DistributionError naming the key."""
    v = d.get(key, default)
    if v is None:
        if required:
            raise DistributionError(f"needs {key!r}")
        return None
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        raise DistributionError(f"{key!r} must be a number, got {v!r}")
    v = float(v)
    if math.isnan(v):
        raise DistributionError(f"{key!r} must not be nan")
    return v


@dataclass(frozen=True)
class Dist:
    """One distribution: ``kind`` (one of :data:`KINDS`, or ``"fixed"``) and its numbers."""
    kind: str
    a: float = 0.0            # normal/truncnormal: mean; uniform: low; lognormal: median; fixed: value
    b: float = 1.0            # normal/truncnormal: std; uniform: high; lognormal: sigma
    low: float = -math.inf    # truncnormal bounds
    high: float = math.inf
    values: tuple = ()        # choice

    @property
    def fixed(self):
        """Whether the value is fixed (a bare number)."""
        return self.kind == "fixed"

    def ppf(self, u):
        """Inverse CDF at uniforms ``u`` (array in (0, 1))."""
        u = np.asarray(u, float)
        if self.kind == "fixed":
            return np.full(u.shape, self.a)
        if self.kind == "normal":
            return self.a + self.b * special.ndtri(u)
        if self.kind == "truncnormal":
            lo, hi = (self.low - self.a) / self.b, (self.high - self.a) / self.b
            return stats.truncnorm.ppf(u, lo, hi, loc=self.a, scale=self.b)
        if self.kind == "uniform":
            return self.a + (self.b - self.a) * u
        if self.kind == "lognormal":
            return self.a * np.exp(self.b * special.ndtri(u))
        if self.kind == "choice":
            k = np.minimum((u * len(self.values)).astype(np.int64), len(self.values) - 1)
            return np.asarray(self.values, float)[k]
        raise AssertionError(self.kind)

    def frozen(self):
        """The distribution as a frozen ``scipy.stats`` object (for tests and
        summaries); None for ``fixed`` and ``choice``."""
        if self.kind == "normal":
            return stats.norm(self.a, self.b)
        if self.kind == "truncnormal":
            return stats.truncnorm((self.low - self.a) / self.b, (self.high - self.a) / self.b,
                                   loc=self.a, scale=self.b)
        if self.kind == "uniform":
            return stats.uniform(self.a, self.b - self.a)
        if self.kind == "lognormal":
            return stats.lognorm(self.b, scale=self.a)
        return None


_KEYS = {"normal": {"mean", "std", "rel_std"},
         "truncnormal": {"mean", "std", "rel_std", "low", "high"},
         "uniform": {"low", "high"},
         "lognormal": {"median", "sigma"},
         "choice": {"values"}}


def parse(value, nominal=None, rel_ok=True):
    """A :class:`Dist` from a spec value: a bare number (fixed) or a table
    with ``dist``.  ``nominal``: the value ``mean``/``median`` default to (None:
    they must be given).  Raises :class:`DistributionError` (message without the name)."""
    if isinstance(value, bool) or not isinstance(value, (int, float, dict)):
        raise DistributionError(f"must be a number or a table with 'dist', got {value!r}")
    if not isinstance(value, dict):
        v = float(value)
        if not math.isfinite(v):
            raise DistributionError(f"must be finite, got {v!r}")
        return Dist("fixed", v)
    kind = value.get("dist")
    if kind not in KINDS:
        import difflib
        close = difflib.get_close_matches(str(kind), KINDS, n=1)
        hint = f" (did you mean {close[0]!r}?)" if close else ""
        raise DistributionError(f"dist must be one of {', '.join(KINDS)}, got {kind!r}{hint}")
    extra = sorted(set(value) - _KEYS[kind] - {"dist"})
    if extra:
        raise DistributionError(f"{kind} takes {', '.join(sorted(_KEYS[kind]))}, not {', '.join(extra)}")
    if kind in ("normal", "truncnormal"):
        mean = value.get("mean")
        if mean is None or mean == "nominal":
            if nominal is None:
                raise DistributionError(f"{kind} needs 'mean' here (there is no nominal value)")
            mean = nominal
        mean = _num({"mean": mean}, "mean")
        if ("std" in value) == ("rel_std" in value):
            raise DistributionError(f"{kind} needs exactly one of 'std' and 'rel_std'")
        if "std" in value:
            std = _num(value, "std")
        else:
            if not rel_ok:
                raise DistributionError("rel_std is relative to a nominal value; give 'std' here")
            std = _num(value, "rel_std") * abs(mean)
        if not (std > 0 and math.isfinite(std) and math.isfinite(mean)):
            raise DistributionError(f"{kind} needs a finite mean and a std > 0 (got mean {mean:g}, "
                                    f"std {std:g})")
        if kind == "normal":
            return Dist("normal", mean, std)
        lo, hi = _num(value, "low"), _num(value, "high")
        if not lo < hi:
            raise DistributionError(f"truncnormal needs low < high, got low {lo:g}, high {hi:g}")
        if stats.norm.cdf((hi - mean) / std) - stats.norm.cdf((lo - mean) / std) < 1e-12:
            raise DistributionError(f"truncnormal: [{lo:g}, {hi:g}] holds no probability of "
                                    f"N({mean:g}, {std:g}^2)")
        return Dist("truncnormal", mean, std, lo, hi)
    if kind == "uniform":
        lo, hi = _num(value, "low"), _num(value, "high")
        if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
            raise DistributionError(f"uniform needs finite low < high, got low {lo:g}, high {hi:g}")
        return Dist("uniform", lo, hi)
    if kind == "lognormal":
        med = value.get("median")
        if med is None or med == "nominal":
            if nominal is None:
                raise DistributionError("lognormal needs 'median' here (there is no nominal value)")
            med = nominal
        med, sig = _num({"median": med}, "median"), _num(value, "sigma")
        if not (med > 0 and math.isfinite(med) and sig > 0 and math.isfinite(sig)):
            raise DistributionError(f"lognormal needs median > 0 and sigma > 0, got median {med:g}, "
                                    f"sigma {sig:g}")
        return Dist("lognormal", med, sig)
    vals = value.get("values")
    if not isinstance(vals, list) or not vals:
        raise DistributionError("choice needs a non-empty list 'values'")
    out = []
    for v in vals:
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            raise DistributionError(f"choice values must be finite numbers, got {v!r}")
        out.append(float(v))
    return Dist("choice", values=tuple(out))


@dataclass(frozen=True)
class Correlated:
    """A ``[[correlated]]`` block: multivariate normal over ``names``."""
    names: tuple
    mean: tuple
    cov: tuple
    chol: tuple = field(compare=False, default=())


def correlated(names, mean, cov):
    """A :class:`Correlated` block after checking sizes, symmetry and positive
    definiteness; raises :class:`DistributionError`."""
    if not isinstance(names, list) or not names or not all(isinstance(n, str) for n in names):
        raise DistributionError("'names' must be a non-empty list of names")
    if len(set(names)) != len(names):
        raise DistributionError("'names' lists a name twice")
    k = len(names)
    if not isinstance(mean, list) or len(mean) != k:
        raise DistributionError(f"'mean' must be a list of {k} numbers")
    mu = [_num({"m": v}, "m") for v in mean]
    if not isinstance(cov, list) or len(cov) != k or not all(isinstance(r, list) and len(r) == k for r in cov):
        raise DistributionError(f"'covariance' must be a {k} x {k} list of rows")
    C = np.array([[_num({"c": v}, "c") for v in r] for r in cov], float)
    if not np.all(np.isfinite(C)) or not np.all(np.isfinite(mu)):
        raise DistributionError("'mean' and 'covariance' must be finite")
    if np.max(np.abs(C - C.T)) > 1e-12 * max(1e-300, np.max(np.abs(C))):
        raise DistributionError("'covariance' must be symmetric")
    try:
        L = np.linalg.cholesky(C)
    except np.linalg.LinAlgError:
        raise DistributionError("'covariance' must be positive definite") from None
    return Correlated(tuple(names), tuple(mu), tuple(map(tuple, C)), tuple(map(tuple, L)))


# ----- uniforms -------------------------------------------------------------------------
def name_key(name):
    """Four 32-bit words of sha256(name): the name's part of its stream seeds."""
    h = hashlib.sha256(name.encode()).digest()
    return [int.from_bytes(h[4 * i:4 * i + 4], "little") for i in range(4)]


def _u53(gen, size=None):
    """Uniforms strictly inside (0, 1): (k + 1/2) / 2^53."""
    return (gen.integers(0, 2 ** 53, size=size, dtype=np.int64) + 0.5) / 2.0 ** 53


def stream(seed, run, name):
    """The generator of (seed, run, name)."""
    return np.random.Generator(np.random.PCG64(np.random.SeedSequence([seed, run] + name_key(name))))


def _name_stream(seed, name, tag):
    """A generator of (seed, name) for whole-campaign draws (LHS permutation, Sobol shift)."""
    return np.random.Generator(np.random.PCG64(np.random.SeedSequence([seed] + name_key(name),
                                                                      spawn_key=(tag,))))


def uniforms(scheme, seed, runs_total, runs, names):
    """``(len(runs), len(names))`` uniforms in (0, 1) for the run indices ``runs``."""
    runs = np.asarray(runs, np.int64)
    U = np.empty((len(runs), len(names)))
    if scheme == "sobol" and names:
        U[:] = _sobol(seed, runs, names)
        return U
    for j, name in enumerate(names):
        own = np.array([_u53(stream(seed, int(r), name)) for r in runs])
        if scheme == "lhs":
            perm = _name_stream(seed, name, 1).permutation(runs_total)
            own = (perm[runs] + own) / runs_total
        U[:, j] = own
    return U


def _sobol(seed, runs, names):
    """Digitally shifted Sobol' uniforms of ``runs`` for ``names``."""
    from scipy.stats import qmc
    n = int(runs.max()) + 1 if len(runs) else 0
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")    # balance warnings for n not a power of 2
        pts = qmc.Sobol(len(names), scramble=False, bits=SOBOL_BITS).random(n)
    ints = np.round(pts[runs] * 2.0 ** SOBOL_BITS).astype(np.int64)
    shifts = np.array([_name_stream(seed, nm, 2).integers(0, 2 ** SOBOL_BITS) for nm in names], np.int64)
    return ((ints ^ shifts[None, :]) + 0.5) / 2.0 ** SOBOL_BITS


def draw(scheme, seed, runs_total, runs, dists, blocks):
    """Values of every dispersed name for the run indices ``runs``: ``{name:
    array}``.  ``dists``: ordered ``{name: Dist}`` (fixed ones included, they
    take no dimension); ``blocks``: :class:`Correlated` blocks."""
    dims = [n for n, d in dists.items() if not d.fixed] + [n for b in blocks for n in b.names]
    U = uniforms(scheme, seed, runs_total, runs, dims)
    col = {n: U[:, j] for j, n in enumerate(dims)}
    out = {}
    for n, d in dists.items():
        out[n] = d.ppf(col[n]) if not d.fixed else np.full(len(runs), d.a)
    for b in blocks:
        Z = special.ndtri(np.column_stack([col[n] for n in b.names]))
        X = np.asarray(b.mean)[None, :] + Z @ np.asarray(b.chol).T
        for j, n in enumerate(b.names):
            out[n] = X[:, j]
    return out
