"""The rotor rate loop of docs/montecarlo/gyrostat_controller.toml: a
digital proportional controller of the gyrostat's rotor rate.

The campaign names it ``controller = "rate_loop:rate_loop"``; the spec's
folder is importable while the reference is resolved, so this file sits
beside the spec.  It takes ``params`` (the run's parameter values, name ->
value), so the gain is scheduled on the run's rotor inertia: the loop's
discrete pole 1 - a k Ts, a = (I3 + Is) / (I3 Is), then varies with I3 only.
"""
REF = 9.0            # rotor rate command [rad/s]
BANDWIDTH = 0.2      # k / Is [1/s]
RATE = 7             # rotor_angle_dot in the gyrostat's state order (describe gyrostat)


def rate_loop(t, x, params):
    """The motor torque [N m] at time t for state x: -k (rotor rate - REF), k = BANDWIDTH * Is."""
    k = BANDWIDTH * params["Is"]
    return [-k * (x[RATE] - REF)]
