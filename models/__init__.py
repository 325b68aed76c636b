"""The vehicle catalogue: one module per model, each with ``DESCRIPTION``,
``OPTIONS`` (build options) and ``build(**options) -> generator.Model``."""

#: The catalogue that ``make generate`` writes into ``generated/<variant>/``:
#: (model, build options, variant name).  The variant name of the default
#: options is the model name; it is also the folder and the C prefix.
VARIANTS = [
    ("rigid_body", {}, "rigid_body"),
    ("gyrostat", {}, "gyrostat"),
    ("double_pendulum", {}, "double_pendulum"),
    ("seltzer1973", {}, "seltzer1973"),
    ("seltzer1973", {"form": "angle"}, "seltzer1973_angle"),
    ("spinning_beam", {}, "spinning_beam"),
    ("cantilever_plate", {}, "cantilever_plate"),
    ("hybrid_beam", {}, "hybrid_beam"),
    ("hub_hinged_panels", {}, "hub_hinged_panels"),
    ("hub_spinning_body", {}, "hub_spinning_body"),
    ("samin_flap", {}, "samin_flap"),
    ("samin_inplane", {}, "samin_inplane"),
    ("samin_slider", {}, "samin_slider"),
    ("samin_flap", {"frame": "mean"}, "samin_flap_mean"),
    ("samin_flap", {"frame": "principal"}, "samin_flap_principal"),
    ("samin_flap", {"frame": "principal3"}, "samin_flap_principal3"),
    ("samin_flap", {"frame": "tisserand"}, "samin_flap_tisserand"),
    ("samin_inplane", {"frame": "mean"}, "samin_inplane_mean"),
    ("samin_inplane", {"frame": "principal"}, "samin_inplane_principal"),
    ("samin_inplane", {"frame": "principal3"}, "samin_inplane_principal3"),
    ("samin_inplane", {"frame": "tisserand"}, "samin_inplane_tisserand"),
    ("samin_slider", {"frame": "mean"}, "samin_slider_mean"),
    ("samin_slider", {"frame": "principal"}, "samin_slider_principal"),
    ("samin_slider", {"frame": "principal3"}, "samin_slider_principal3"),
    ("samin_slider", {"frame": "tisserand"}, "samin_slider_tisserand"),
    ("dual_spin", {}, "dual_spin"),
    ("dual_spin", {"damper": "platform", "fuel": "rotor"}, "dual_spin_damperplatform_fuelrotor"),
    ("dual_spin", {"damper": "platform", "fuel": "rotor", "arrays": 2},
     "dual_spin_damperplatform_fuelrotor_arrays2"),
    ("rigid_libration", {}, "rigid_libration"),
    # Modi et al. 1983, the headline (six deploying beams, 54 states) and with the mass centre held at O_r
    # (cm_shift=off): on the structured path (issue 14) the six beams share one function; the shifting
    # mass centre couples them through an auxiliary velocity (docs/structured.md)
    ("modi_deploying", {}, "modi_deploying"),
    ("modi_deploying", {"cm_shift": "off"}, "modi_deploying_cm_shiftoff"),
    # FE bodies (issue 18): fe_spinning_beam's constants are machine independent (double-double
    # refined modes, 12-digit invariants) and its C is 0.23 MB.  fe_spacecraft is not here: its C
    # is 16 MB (the jac unit 8.8 MB), over the 3 MB-per-variant budget, and its plate matrices come
    # from scikit-fem; `python -m generator generate fe_spacecraft -o DIR`, timed by make bench.
    ("fe_spinning_beam", {}, "fe_spinning_beam"),
]
