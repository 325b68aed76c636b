"""Rotation kinematics on CasADi SX (and plain numbers).

Conventions (fixed for the whole project):

* Direction-cosine matrices are *passive*: ``C_BN`` maps inertial components to
  body components, ``v_B = C_BN v_N``.
* Angular velocity ``w`` is in body components unless a name says otherwise.
* A rotation sequence is a string of three axis digits, e.g. ``"321"``: rotate
  by ``th[0]`` about axis 3, then by ``th[1]`` about the new axis 2, then by
  ``th[2]`` about the newest axis 1.  In general ``C_BN = R_k(th3) R_j(th2)
  R_i(th1)`` for the sequence ``"ijk"``.
* Quaternions are scalar-first, ``(q0, q1, q2, q3)``, with ``C_BN`` as in
  Schaub & Junkins (Euler parameters).

The functions accept SX or numbers: they only use ``casadi`` arithmetic.

:class:`Frame` is the record a component hangs on: the motion of its parent
body (angular velocity, origin position and velocity, orientation).
"""
from dataclasses import dataclass

import casadi as ca

from .errors import DomainError, ModelDefinitionError

#: Every valid Euler (symmetric, i == k) and Kardan/Tait-Bryan (all distinct) sequence.
SEQUENCES = ("121", "131", "212", "232", "313", "323",
             "123", "132", "213", "231", "312", "321")


def _vector3(value, what, frame):
    if value is None:
        return None
    v = ca.vertcat(*value) if isinstance(value, (list, tuple)) else ca.SX(value)
    if v.shape != (3, 1):
        raise ModelDefinitionError(f"frame {frame!r}: {what} must be a 3-vector, got shape {v.shape}")
    return v


def axes_matrix(axes):
    """A component's axes ``C_BA`` (columns a1, a2, a3 in the parent's axes)
    as CasADi: the identity for ``None``, a DM when every entry is a number,
    else an SX.  Symbolic axes let one component function serve instances
    that differ only in orientation (Modi's beams along +-x, +-y, +-z), the
    axes then being a per-instance argument (docs/structured.md)."""
    if axes is None:
        return ca.DM.eye(3)
    A = ca.SX(axes)
    if A.shape != (3, 3):
        raise ModelDefinitionError(f"axes must be 3x3, got shape {A.shape}")
    return ca.DM(A) if A.is_constant() else A


@dataclass(frozen=True)
class Frame:
    """The frame a component hangs on: the motion of its parent body, in that
    body's axes.

    * ``w``: angular velocity of the body (body components);
    * ``r``: position of the body's origin from the system's reference point
      (body components); ``None`` when the origin *is* the reference point;
    * ``v``: inertial velocity of that origin (body components); ``None``
      when it is at rest (a free vehicle about its mass centre, a fixed base);
    * ``C``: the orientation ``C_BN`` (inertial to body), where a component
      needs it (gravity, inertial outputs); ``None`` otherwise.

    Components place themselves in this frame with their own ``root`` and
    ``axes`` (e.g. a beam's root position and its axes ``C_BA``).  Build one
    from an attitude (:meth:`Frame.of`), a prescribed motion (``Frame(w=...)``
    with expressions of ``m.t``), or :meth:`Frame.fixed` for a base at rest."""
    w: object
    r: object = None
    v: object = None
    C: object = None
    name: str = "body"

    def __post_init__(self):
        w = _vector3(self.w, "the angular velocity w", self.name)
        if w is None:
            raise ModelDefinitionError(f"frame {self.name!r}: the angular velocity w is required")
        object.__setattr__(self, "w", w)
        object.__setattr__(self, "r", _vector3(self.r, "the origin position r", self.name))
        object.__setattr__(self, "v", _vector3(self.v, "the origin velocity v", self.name))
        if self.C is not None:
            C = ca.SX(self.C)
            if C.shape != (3, 3):
                raise ModelDefinitionError(f"frame {self.name!r}: C must be 3x3, got shape {C.shape}")
            object.__setattr__(self, "C", C)

    @classmethod
    def of(cls, attitude, r=None, v=None):
        """The frame of a body with attitude ``attitude`` (a
        :class:`generator.core.model.Attitude`): its body rates and ``C_BN``."""
        return cls(attitude.w, r, v, attitude.C_BN, attitude.part)

    @classmethod
    def fixed(cls, name="ground"):
        """An inertially fixed frame (a clamped base at rest)."""
        return cls(ca.SX.zeros(3), name=name)


def skew(v):
    """Cross-product matrix: ``skew(a) @ b == a x b``."""
    return ca.vertcat(ca.horzcat(0, -v[2], v[1]),
                      ca.horzcat(v[2], 0, -v[0]),
                      ca.horzcat(-v[1], v[0], 0))


def rot(axis, a):
    """Elementary passive rotation matrix about body ``axis`` (1, 2 or 3) by angle ``a``."""
    c, s = ca.cos(a), ca.sin(a)
    if axis == 1:
        return ca.vertcat(ca.horzcat(1, 0, 0), ca.horzcat(0, c, s), ca.horzcat(0, -s, c))
    if axis == 2:
        return ca.vertcat(ca.horzcat(c, 0, -s), ca.horzcat(0, 1, 0), ca.horzcat(s, 0, c))
    if axis == 3:
        return ca.vertcat(ca.horzcat(c, s, 0), ca.horzcat(-s, c, 0), ca.horzcat(0, 0, 1))
    raise DomainError(f"rotation axis must be 1, 2 or 3, got {axis!r}")


def unit(axis):
    """Unit vector along body axis 1, 2 or 3 as a 3x1 DM."""
    e = ca.DM.zeros(3, 1)
    e[axis - 1] = 1
    return e


def check_sequence(seq):
    """Return the three axes of a rotation sequence, or raise naming it."""
    seq = str(seq)
    if seq not in SEQUENCES:
        raise DomainError(
            f"unsupported rotation sequence {seq!r}: use one of {', '.join(SEQUENCES)} "
            "(three axis digits, no axis repeated twice in a row)")
    return tuple(int(c) for c in seq)


def dcm_from_euler(seq, th):
    """Passive DCM ``C_BN = R_k(th3) R_j(th2) R_i(th1)`` for sequence ``"ijk"``."""
    i, j, k = check_sequence(seq)
    return ca.mtimes([rot(k, th[2]), rot(j, th[1]), rot(i, th[0])])


def euler_rate_matrix(seq, th):
    """``B(th)`` with body rates ``w = B(th) th_dot`` for sequence ``seq``.

    Columns: ``b1 = R_k R_j e_i``, ``b2 = R_k e_j``, ``b3 = e_k``.
    """
    i, j, k = check_sequence(seq)
    Rk, Rj = rot(k, th[2]), rot(j, th[1])
    return ca.horzcat(ca.mtimes([Rk, Rj, unit(i)]), ca.mtimes(Rk, unit(j)), unit(k))


def euler_kinematics(seq, th):
    """``W(th)`` with ``th_dot = W(th) w`` (inverse of :func:`euler_rate_matrix`).

    Built by Cramer's rule from the structure of ``B`` so that the SX
    expression stays compact: the determinant is ``(R_j e_i) . (e_j x e_k)``,
    i.e. ``+-cos th2`` for Kardan sequences and ``+-sin th2`` for symmetric
    Euler sequences (the gimbal-lock singularities).
    """
    i, j, k = check_sequence(seq)
    Rk, Rj = rot(k, th[2]), rot(j, th[1])
    ei, ej, ek = unit(i), unit(j), unit(k)
    Rj_ei = ca.mtimes(Rj, ei)
    det = ca.dot(Rj_ei, ca.cross(ej, ek))
    r1 = ca.mtimes(Rk, ca.cross(ej, ek))            # b2 x b3
    r2 = ca.mtimes(Rk, ca.cross(ek, Rj_ei))         # b3 x b1 (R_k e_k = e_k)
    r3 = ca.mtimes([Rk, Rj, ca.cross(ei, ej)])      # b1 x b2 (R_j e_j = e_j)
    return ca.vertcat(r1.T / det, r2.T / det, r3.T / det)


def euler_singularity(seq, th):
    """The scalar that vanishes at gimbal lock: the determinant of ``B(th)``."""
    i, j, k = check_sequence(seq)
    return ca.dot(ca.mtimes(rot(j, th[1]), unit(i)), ca.cross(unit(j), unit(k)))


def euler321_from_dcm(C):
    """Angles (th1 about 3, th2 about 2, th3 about 1) of a passive 3-2-1 DCM (numbers)."""
    import math
    return (math.atan2(C[0][1], C[0][0]), -math.asin(max(-1.0, min(1.0, C[0][2]))),
            math.atan2(C[1][2], C[2][2]))


def dcm_from_quaternion(q):
    """Passive DCM ``C_BN`` from a scalar-first unit quaternion."""
    q0, q1, q2, q3 = q[0], q[1], q[2], q[3]
    return ca.vertcat(
        ca.horzcat(q0**2 + q1**2 - q2**2 - q3**2, 2 * (q1 * q2 + q0 * q3), 2 * (q1 * q3 - q0 * q2)),
        ca.horzcat(2 * (q1 * q2 - q0 * q3), q0**2 - q1**2 + q2**2 - q3**2, 2 * (q2 * q3 + q0 * q1)),
        ca.horzcat(2 * (q1 * q3 + q0 * q2), 2 * (q2 * q3 - q0 * q1), q0**2 - q1**2 - q2**2 + q3**2))


def quaternion_kinematics(q):
    """``W(q)`` (4x3) with ``q_dot = W(q) w``, ``w`` in body axes."""
    q0, q1, q2, q3 = q[0], q[1], q[2], q[3]
    return 0.5 * ca.vertcat(ca.horzcat(-q1, -q2, -q3),
                            ca.horzcat(q0, -q3, q2),
                            ca.horzcat(q3, q0, -q1),
                            ca.horzcat(-q2, q1, q0))


def body_rates_from_euler(seq, th, th_dot):
    """Body angular velocity ``w = B(th) th_dot`` of an inertially referenced sequence."""
    return ca.mtimes(euler_rate_matrix(seq, th), th_dot)


def inertial_rates(C_BN, w_body):
    """Angular velocity in inertial components, ``w_N = C_BN^T w_B``."""
    return ca.mtimes(C_BN.T, w_body)


def rotating_frame_attitude(seq, th, th_dot, w_frame):
    """Attitude relative to a moving reference frame F.

    Returns ``(C_BF, w_B)`` with ``w_B = C_BF w_F + B(th) th_dot``, where
    ``w_F`` is the frame's own angular velocity in F components.  This one
    construction covers the paper conventions used in ``models/``:

    * Samin 1975 sec. 2 (angle form): ``seq="123"``, F spinning at ``w0``
      about axis 3, ``w_F = (0, 0, w0)``; linearised it gives
      ``w = (th1' - w0 th2, th2' + w0 th1, th3' + w0)``.
    * Modi et al. eq. (1): libration relative to the orbital frame,
      ``seq="321"`` with angles ``(gamma, beta, alpha)`` (roll about z0,
      yaw about y', pitch about x'') and ``w_F = (Omega, 0, 0)``, Omega the
      true-anomaly rate about the orbit normal x0.
    """
    C = dcm_from_euler(seq, th)
    return C, ca.mtimes(C, w_frame) + body_rates_from_euler(seq, th, th_dot)


def samin_spinning_frame(th, th_dot, w0, t):
    """Samin 1975 sec. 2: small angles ``th`` (1-2-3) relative to a frame spinning
    at ``w0`` about inertial axis 3.  Returns ``(C_BN, w_B)``."""
    C_BF, w = rotating_frame_attitude("123", th, th_dot, ca.vertcat(0, 0, w0))
    return ca.mtimes(C_BF, rot(3, w0 * t)), w


def modi_libration(gamma, beta, alpha, rates, Omega):
    """Modi et al. eq. (1): ``C_bo = R_x(alpha) R_y(beta) R_z(gamma)`` and the body
    rates including the orbital rate ``Omega`` about the orbit normal x0.
    ``rates`` is ``(gamma_dot, beta_dot, alpha_dot)``."""
    return rotating_frame_attitude("321", ca.vertcat(gamma, beta, alpha), rates,
                                   ca.vertcat(Omega, 0, 0))


def cherchas_attitude(alpha3, alpha2, alpha1, rates):
    """Cherchas 1971 sec. 3: inertial -> platform by 3-2-1 angles
    ``(alpha3, alpha2, alpha1)``.  Returns ``(C_BN, w_B)``."""
    th = ca.vertcat(alpha3, alpha2, alpha1)
    return dcm_from_euler("321", th), body_rates_from_euler("321", th, rates)
