"""Mode shapes of a linearization (issue 16 item 6c): for every vibration
mode, the eigenvector of A by state.

The modes are the eigenvalues with a positive imaginary part
(:func:`generator.analysis.eigen.oscillatory`: above round-off) that
:func:`generator.analysis.eigen.analyse` does not set aside as structural
(zeros of cyclic coordinates and conserved momenta, +-i*rate of declared
rates, the eigenvalues of the attitude kinematics); one per conjugate pair.
Each eigenvector (of A on the constraint tangent space, mapped back to the
states for a constrained model) is normalized so that its largest component
is exactly 1; :meth:`ModeShape.dominant` lists the components above a
fraction of it.
"""
from dataclasses import dataclass
import math

import numpy as np

from .eigen import oscillatory, structural_mask

#: Components above this fraction of the largest are a mode's dominant ones.
DOMINANT = 1e-3


@dataclass
class ModeShape:
    eigenvalue: complex
    frequency_rad_s: float        # |lambda|
    damping_ratio: float          # -Re(lambda) / |lambda|
    states: list
    vector: np.ndarray            # complex, by state; the largest component is 1

    @property
    def frequency_hz(self):
        return self.frequency_rad_s / (2 * math.pi)

    def dominant(self, rtol=DOMINANT):
        """``[(state, component)]`` with |component| >= ``rtol`` (the largest is 1), in state order."""
        return [(n, complex(c)) for n, c in zip(self.states, self.vector) if abs(c) >= rtol]


def mode_shapes(lin):
    """The :class:`ModeShape` of every vibration mode of Linearization ``lin``, by frequency."""
    Ar = lin.A_reduced
    if not Ar.size:
        return []
    ev, V = np.linalg.eig(Ar)
    structural, _, tol = structural_mask(ev, lin.structural_rates, lin.kinematic_eigenvalues)
    out = []
    for k in np.flatnonzero(~structural & np.array([oscillatory(z, tol) for z in ev], bool)):
        v = V[:, k] if lin.tangent is None else lin.tangent @ V[:, k]
        j = int(np.argmax(np.abs(v)))
        v = v / v[j]
        v[j] = 1.0                                   # exactly, not 1 - 1e-16
        z = complex(ev[k])
        out.append(ModeShape(z, abs(z), -z.real / abs(z), list(lin.states), v))
    return sorted(out, key=lambda s: s.frequency_rad_s)
