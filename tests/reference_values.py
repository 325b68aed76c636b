"""Frozen values of the function table, the reference of issue 14's
equality test (tests/core/test_reference_values.py).

:func:`sample` draws, with a fixed seed per variant, 20 points (t, x, u, p)
within +-1 % of the defaults (parameters) and of the operating point
(states; an entry that is 0 there gets +-0.01 in its own unit, so that the
deformations are exercised too), plus random directions, and evaluates rhs,
jac, jvp and vjp.  ``python tests/reference_values.py`` (run once, on the
code before issue 14 changed the factorization) wrote
``tests/data/reference_values.npz``; the test evaluates the current code at
the same points and compares.  ``python tests/reference_values.py VARIANT ...``
adds variants to the file.  ``modi_deploying_cm_shiftoff`` was added on
2026-12-25 from the code of commit 26d7d4c: before its appendages carried the
gravity-gradient field, when it was on the straight-line path.
"""
import hashlib
import os
import sys

import numpy as np

POINTS = 20
#: the headline vehicle is not in models.VARIANTS (generated on demand) but is checked too
EXTRA = [("modi_deploying", {}, "modi_deploying")]
DATA = os.path.join(os.path.dirname(os.path.abspath(__file__)), "data", "reference_values.npz")


def variants():
    import models
    return list(models.VARIANTS) + EXTRA


def _seed(variant):
    return int.from_bytes(hashlib.sha256(variant.encode()).digest()[:4], "little")


def _points(model, F, variant):
    """The sample points: ``[(t, x, u, p, dx, du, dp, xdot_bar)]``."""
    rng = np.random.default_rng(_seed(variant))
    names, p0 = model.param_names, np.array(model.param_vector(), float)
    nx, nu = len(model.state_names), len(model.input_names)
    out = []
    while len(out) < POINTS:
        p = p0 * (1 + 0.01 * rng.uniform(-1, 1, p0.size))
        try:
            model.resolve_params(dict(zip(names, p)))
        except Exception:            # a draw outside a domain or condition: draw again
            continue
        x0, u0 = (np.array(a, float).ravel() for a in F["operating_point"](p))
        x = x0 + 0.01 * rng.uniform(-1, 1, nx) * np.maximum(1.0, np.abs(x0))
        u = u0 + 0.01 * rng.uniform(-1, 1, nu) * np.maximum(1.0, np.abs(u0))
        t = rng.uniform(0.0, 10.0)
        dirs = (rng.normal(size=nx), rng.normal(size=nu), rng.normal(size=p.size), rng.normal(size=nx))
        out.append((t, x, u, p) + dirs)
    return out


def sample(model, variant):
    """``{name: array}`` of the points and of rhs, jac, jvp and vjp there."""
    F = model.functions()
    rows = {k: [] for k in ("t", "x", "u", "p", "dx", "du", "dp", "xdot_bar",
                            "xdot", "dfdx", "dfdu", "dfdp", "dxdot", "x_bar", "u_bar", "p_bar")}
    for t, x, u, p, dx, du, dp, xb in _points(model, F, variant):
        vals = {"t": t, "x": x, "u": u, "p": p, "dx": dx, "du": du, "dp": dp, "xdot_bar": xb,
                "xdot": F["rhs"](t, x, u, p)[0],
                "dxdot": F["jvp"](t, x, u, p, dx, du, dp)[1]}
        vals["dfdx"], vals["dfdu"], vals["dfdp"] = F["jac"](t, x, u, p)[:3]
        vals["x_bar"], vals["u_bar"], vals["p_bar"] = F["vjp"](t, x, u, p, xb)[:3]
        for k, v in vals.items():
            rows[k].append(np.array(v.full() if hasattr(v, "full") else v, float))
    return {k: np.array(v) for k, v in rows.items()}


def main(only=()):
    """Sample every variant, or only the variants named in ``only`` and merge
    them into the existing file (a variant added to the catalogue later is
    frozen from the code before the change that could affect it)."""
    import generator
    data = {} if not only else {k: v for k, v in np.load(DATA).items()}
    for name, opts, variant in variants():
        if only and variant not in only:
            continue
        print(variant, flush=True)
        for k, v in sample(generator.load(name, **opts), variant).items():
            data[f"{variant}/{k}"] = v
    np.savez_compressed(DATA, **data)
    print(f"wrote {DATA} ({os.path.getsize(DATA)} bytes)")


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
