"""What the generated header says about a variant's conventions: the
attitude parametrizations (Euler sequence or quaternion, the DCM formula,
the singularity) and the angular momentum (reference point, frame, source).

Each function returns a list of plain-text paragraphs; the templates wrap
them into the header comment and the generated README.
"""
from ..core import kinematics


def _euler_doc(att):
    """The paragraph of an Euler-angle attitude."""
    i, j, k = kinematics.check_sequence(att.parametrization)
    n = [att.q[m].name() for m in range(3)]
    w = ", ".join(att.w[m].name() for m in range(3))
    symmetric = i == k
    sing = f"sin({n[1]}) = 0" if symmetric else f"cos({n[1]}) = 0"
    return (f"{att.part}: {i}-{j}-{k} Euler angles {n[0]}, {n[1]}, {n[2]} (radians): the body "
            f"frame B is reached from the inertial frame N by a rotation {n[0]} about axis {i}, "
            f"then {n[1]} about the new axis {j}, then {n[2]} about the newest axis {k}; "
            f"C_BN = R{k}({n[2]}) R{j}({n[1]}) R{i}({n[0]}), R_a(angle) the elementary passive "
            "rotation (R3(a) = [cos a, sin a, 0; -sin a, cos a, 0; 0, 0, 1]). Body rates "
            f"{w} (B components); the angle rates th' = W(th) w are singular (gimbal lock) "
            f"where {sing}.")


def _quaternion_doc(att):
    """The paragraph of a quaternion attitude."""
    n = [att.q[m].name() for m in range(4)]
    w = ", ".join(att.w[m].name() for m in range(3))
    return (f"{att.part}: scalar-first quaternion {', '.join(n)} ({n[0]} = cos(angle/2), "
            f"({n[1]}, {n[2]}, {n[3]}) = sin(angle/2) times the rotation axis, in N and B alike); "
            f"C_BN = C(q) / |q|^2 with C(q) = [q0^2+q1^2-q2^2-q3^2, 2(q1q2+q0q3), 2(q1q3-q0q2); "
            "2(q1q2-q0q3), q0^2-q1^2+q2^2-q3^2, 2(q2q3+q0q1); 2(q1q3+q0q2), 2(q2q3-q0q1), "
            "q0^2-q1^2-q2^2+q3^2], exactly orthogonal for any q != 0, so |q| need not be 1 "
            f"(q' = W(q) w keeps |q| in exact arithmetic; renormalizing is allowed). Body rates "
            f"{w} (B components); q' = 1/2 [-q1 -q2 -q3; q0 -q3 q2; q3 q0 -q1; -q2 q1 q0] w.")


def attitude_docs(model):
    """One paragraph per inertial attitude of ``model`` (``Model.attitude``),
    preceded by the common convention, or a sentence saying there is none."""
    head = ("Direction-cosine matrices are passive: C_BN maps inertial (N) components to body "
            "(B) components, v_B = C_BN v_N; angular velocities are in body components.")
    out = [head]
    for att in model.attitudes:
        out.append(_quaternion_doc(att) if att.parametrization == "quaternion" else _euler_doc(att))
    if not model.attitudes:
        out.append("This model has no inertial attitude coordinates (Model.attitude); angles "
                   "among its Lagrange coordinates are described in the state table below.")
    else:
        out.append("Other angles among the Lagrange coordinates, if any, are described in the "
                   "state table below.")
    return out


def momentum_doc(model, eq):
    """The paragraph about ``<v>_momentum``: what h_inertial is, about which
    point, in which frame, and where it comes from."""
    if not eq.has_momentum:
        return ["This model declares no angular momentum (HAS_MOMENTUM = 0): "
                "h_inertial is written as 0."]
    if model.h_inertial is not None:
        src = "declared by the model (Model.set_angular_momentum)"
    else:
        att = model.attitudes[0]
        src = (f"H_B = dT/dw of the body rates of {att.part} (the Euler-Poincare momentum, "
               f"Samin 1975 sec. 1), h_inertial = C_BN^T H_B with the C_BN of {att.part}")
    return [f"h_inertial is the total angular momentum of the vehicle in inertial (N) "
            f"components, about the point its kinetic energy is written about: the vehicle's "
            f"centre of mass when translation is eliminated or not modelled (a free vehicle), "
            f"the fixed origin of a vehicle on a fixed base.  Source: {src}."]
