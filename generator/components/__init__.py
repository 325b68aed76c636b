"""Physical components: each registers its coordinates, energies, forces and
outputs on a :class:`generator.core.model.Model` through its public methods
and returns a typed record.

Owns bodies and point masses (:mod:`.bodies`), beams (:mod:`.beam`), plates
(:mod:`.plate`), rotors (:mod:`.rotor`), dampers (:mod:`.damper`), fuel
(:mod:`.fuel`), solar arrays (:mod:`.arrays`, with the FRUSA model in
:mod:`.frusa` and mode-data files in :mod:`.mode_data`), the orbit and gravity gradient
(:mod:`.orbit`), deployment (:mod:`.deploy`), reference-frame constraints
(:mod:`.frames`) and the free-system (centre of mass) reduction
(:mod:`.free_system`); the argument checks of the public ``add_*``
(:mod:`.checks`).

May import: :mod:`generator.core` only.
"""
