"""Free rigid hub with N rigid panels on torsional-spring hinges.

The vehicle of Basilisk's ``hingedRigidBodyStateEffector`` (Allard, Schaub
& Piggott 2016, "General hinged solar panel dynamics approximating
first-order spacecraft flexing"; the module's documentation, secModelDescription),
with its parameter meanings, derived here from energies:

* hub: mass ``hub_m``, inertia tensor ``hub_J..`` about its own centre of
  mass Bc in hub axes B, Bc at ``hub_rc1..3`` from the hub reference point B
  (Basilisk ``mHub``, ``IHubPntBc_B``, ``r_BcB_B``);
* panel i: hinge point H_i at ``panel<i>_rH1..3`` (``r_HB_B``), hinge frame
  ``C_HB = R1(roll) R2(pitch) R3(yaw)`` (``dcm_HB``, passive, from the 3-2-1
  angles ``panel<i>_yaw, _pitch, _roll``), mass ``panel<i>_m``, principal
  inertias ``panel<i>_I1..3`` about the panel centre S_i in S axes
  (``IPntS_S``, diagonal as Basilisk assumes), hinge-to-centre distance
  ``panel<i>_d``, torsional spring ``panel<i>_k`` and damper ``panel<i>_c``;
* the panel frame is the hinge frame turned by the hinge angle theta_i about
  h2, ``C_SH = R2(theta_i)`` (Basilisk ``dcm_SH = M2(theta)``), and the
  centre sits at ``r_S = r_H - d s1`` (s1 the first S axis);
* inputs: hub torque ``L1..L3`` (body axes) and hinge motor torques
  ``panel<i>_u`` (panel about h2, reaction on the hub).

The spacecraft is free: translation is eliminated by momentum conservation
(:mod:`generator.components.free_system`, König), so the states are the hub attitude,
its body rates and the hinge angles and rates.  The energy is
``T = T_trans(about the system centre of mass) + 1/2 w.J w + sum 1/2 w_S.I_S w_S``,
``V = sum 1/2 k theta^2``, ``R = sum 1/2 c theta_dot^2``; the equations come
from the engine (Euler-Poincare rows for the hub rates, Lagrange rows for
the hinges): Basilisk's eqs. (Rbddot3), (Final6), (solar_panel_final3) with
the translational row solved out.

Default geometry: panel i hinged at radius ``R_i`` (the ``rH`` defaults) at
azimuth 2 pi i / N in the hub's 1-2 plane, h2 tangential and h1 pointing
inward (``yaw = 2 pi i / N + pi``) so that the panel extends radially
outward, flapping out of the plane.  The operating point is the steady spin
``Omega`` about hub axis 3 with the panels flat (a relative equilibrium for
the symmetric default vehicle).
"""
import math

import casadi as ca

from generator import (basilisk_hub, body_rate, centre_of_mass, dcm_from_euler, Model, Option, rot,
                       rotational_energy, translational_energy)

DESCRIPTION = ("free rigid hub + N rigid panels on torsional-spring/damper hinges "
               "(Basilisk hingedRigidBodyStateEffector), translation eliminated")
OPTIONS = {
    "panels": Option(2, "number of hinged panels", minimum=1, maximum=96),
    "attitude": Option("quaternion", "hub attitude coordinates: quaternion or a rotation "
                       "sequence (321, 312)", choices=("quaternion", "321", "312")),
}


def build(panels=2, attitude="quaternion"):
    m = Model("hub_hinged_panels", DESCRIPTION, {"panels": panels, "attitude": attitude})
    m.part("hub", "rigid body", "free hub; body axes B at the reference point B")
    mh, Jh, rc = basilisk_hub(m)
    Om = m.parameter("Omega", 0.05, "rad/s", "nominal spin rate about hub axis 3")
    L = ca.vertcat(*[m.input(f"L{k}", "N*m", f"external torque on the hub about body axis {k}")
                     for k in (1, 2, 3)])
    att = m.attitude("hub", attitude)
    w = att.w

    masses, positions, rates = [mh], [rc], [ca.SX.zeros(3)]
    T_rot = rotational_energy(w, Jh)
    V, R = 0, 0
    for i in range(1, panels + 1):
        pn = f"panel{i}"
        m.part(pn, "rigid panel", f"hinged at H_{i}, rotates about h2")
        az = 2 * math.pi * (i - 1) / panels
        mp = m.parameter(f"{pn}_m", 100.0, "kg", f"mass of panel {i} (mass)", ">0")
        Ip = [m.parameter(f"{pn}_I{k}", d, "kg*m^2",
                          f"principal inertia of panel {i} about its centre S, S axis {k} (IPntS_S)", ">0")
              for k, d in zip((1, 2, 3), (100.0, 50.0, 50.0))]
        d = m.parameter(f"{pn}_d", 1.5, "m", f"distance from hinge H to the centre S of panel {i} (d)", ">=0")
        k = m.parameter(f"{pn}_k", 100.0, "N*m/rad", f"hinge torsional spring of panel {i} (k)", ">=0")
        c = m.parameter(f"{pn}_c", 0.0, "N*m*s/rad", f"hinge damper of panel {i} (c)", ">=0")
        rH = ca.vertcat(*[m.parameter(f"{pn}_rH{j}", dflt, "m",
                                      f"hinge point H of panel {i} from B, axis {j} (r_HB_B)")
                          for j, dflt in zip((1, 2, 3), (0.5 * math.cos(az), 0.5 * math.sin(az), 0.0))])
        ang = ca.vertcat(*[m.parameter(f"{pn}_{a}", dflt, "rad",
                                       f"hinge frame of panel {i}: 3-2-1 angle {a} of dcm_HB")
                           for a, dflt in (("yaw", az + math.pi), ("pitch", 0.0), ("roll", 0.0))])
        for a, b, cc in ((0, 1, 2), (1, 2, 0), (2, 0, 1)):
            m.add_parameter_condition(Ip[a] + Ip[b] - Ip[cc], f"panel {i} inertia: triangle "
                                      f"inequality I{a + 1} + I{b + 1} >= I{cc + 1}")
        th, thd = m.coordinate(pn, "theta", "rad", f"hinge angle of panel {i} about h2")
        C_HB = dcm_from_euler("321", ang)
        C_SB = ca.mtimes(rot(2, th), C_HB)              # Basilisk dcm_SB = M2(theta) dcm_HB
        s1 = C_SB[0, :].T
        h2 = C_HB[1, :].T
        rS = rH - d * s1
        masses.append(mp)
        positions.append(rS)
        rates.append(body_rate(rS, th, thd))
        T_rot = T_rot + rotational_energy(ca.mtimes(C_SB, w + thd * h2), ca.diag(ca.vertcat(*Ip)))
        V = V + 0.5 * k * th ** 2
        R = R + 0.5 * c * thd ** 2
        u = m.input(f"{pn}_u", "N*m", f"hinge motor torque on panel {i} about h2 (reaction on the hub)")
        m.add_power(u * thd)
    m.add_kinetic_energy(translational_energy(w, masses, positions, rates) + T_rot)
    m.add_potential_energy(V)
    m.add_dissipation(R)
    m.add_force(L, w)
    cm = centre_of_mass(masses, positions)
    for j in range(3):
        m.add_output(f"cm{j + 1}", cm[j], "m", f"system centre of mass from B, hub axis {j + 1}")
    x0 = {"hub_w3": Om}
    if attitude == "quaternion":
        x0["hub_q0"] = 1.0
    m.set_operating_point(x0, kind="steady",
                          doc="spin Omega about hub axis 3, panels flat (symmetric default vehicle)")
    m.add_structural_rate(Om)
    return m
