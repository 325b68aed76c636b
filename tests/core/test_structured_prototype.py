"""Issue 14 stage 2, de-risked (bench/structured_prototype.py,
docs/structured.md): one beam built by the real ``add_beam`` on a scratch
model with local frame rates, root and parameters gives a per-type Function;
two builds serialize identically (one shared type), and the block-arrow
Schur elimination of N instances onto the hub reproduces the engine's
accelerations and (stage 3) its implicit state Jacobian and jvp.  Tolerance 1e-13 relative: the two paths are the same
arithmetic in a different order (measured 2e-16 to 1e-14 up to 199 states)."""
import os
import sys

import pytest

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "..", "bench"))
import structured_prototype as sp  # noqa: E402


@pytest.mark.parametrize("outside", [False, True], ids=["axes-argument", "axes-outside"])
@pytest.mark.parametrize("N", [1, 3])
def test_per_type_elimination_equals_the_engine(N, outside):
    """Both placements: root and axes as per-instance arguments of the shared
    function, or the function in beam axes with the assembly rotating."""
    r = sp.compare(N, seed=7, timed=False, outside=outside)
    assert r["shared"]
    assert r["err"] < 1e-13
    assert r["jerr"] < 1e-13          # stage 3: the dense d(vdot)/dx from per-type Jacobians
    assert r["verr"] < 1e-13          # stage 3: a jvp from per-type forward-mode functions
