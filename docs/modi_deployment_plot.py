"""README figure: libration angles and tip deflections of modi_deploying (the
headline configuration of Modi et al. 1983: six beams, two modes per
direction, prescribed circular orbit) during an s-curve deployment from
2 m to 20 m in 600 s, starting with a small roll and yaw offset.

    .venv/bin/python docs/modi_deployment_plot.py      # writes docs/img/modi_deployment.png

Takes a few minutes (54 states, one orbit, CVODES BDF at rtol 1e-10).
"""
import os

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import generator  # noqa: E402

HERE = os.path.dirname(os.path.abspath(__file__))
OUT = os.path.join(HERE, "img", "modi_deployment.png")


def main():
    m = generator.load("modi_deploying")
    init = {"body_gamma": np.radians(2.0), "body_beta": np.radians(-1.0)}
    tr = m.simulate(6000.0, 10.0, init=init, rtol=1e-10, atol=1e-12)
    y = dict(zip(m.output_names, tr.y.T))
    t = tr.t
    fig, ax = plt.subplots(3, 1, figsize=(8, 8), sharex=True)
    for name, lab in (("body_alpha", "pitch alpha"), ("body_beta", "yaw beta"),
                      ("body_gamma", "roll gamma")):
        ax[0].plot(t, np.degrees(tr.state(name)), label=lab)
    ax[0].set_ylabel("libration [deg]")
    ax[0].legend(loc="lower left")
    for name, lab in (("beam1_tip_y", "beam +y (local vertical), in orbit plane"),
                      ("beam3_tip_z", "beam +z (local horizontal), in orbit plane"),
                      ("beam3_tip_y", "beam +z, out of plane")):
        ax[1].plot(t, 1e3 * y[name], label=lab)
    ax[1].set_ylabel("tip deflection [mm]")
    ax[1].legend(loc="lower right", fontsize=8)
    ax[2].plot(t, y["L"], color="k")
    ax[2].set_ylabel("deployed length L [m]")
    ax[2].set_xlabel("time [s]  (orbital period 5829 s)")
    fig.suptitle("modi_deploying: six beams deploying 2 m -> 20 m (s-curve, 600 s), circular orbit")
    fig.tight_layout()
    os.makedirs(os.path.dirname(OUT), exist_ok=True)
    fig.savefig(OUT, dpi=110)
    print(f"wrote {OUT}")


if __name__ == "__main__":
    main()
