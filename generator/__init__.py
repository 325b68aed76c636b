"""flexgen: symbolic equations of motion and C code for flexible, spinning spacecraft.

This module is the public API: model files (the catalogue's and users') and
scripts import from ``generator`` only.  README "Write your own model"
documents every name.

Python API::

    import generator
    m = generator.load("gyrostat")            # build options as keywords
    u = generator.load("vehicles/my_vehicle.py", modes=2)   # or a model file's path
    lin = m.linearize(params={"Omega_p": 0})  # Linearization (A, B, eigenvalues, ...)
    traj = m.simulate(10.0, 0.1)               # Trajectory (t, x, energy)
    F = m.functions()                          # the function table, named as the C functions
"""
# the model, its records and the catalogue
from .analysis.vehicle import Model
from .analysis.eigen import Linearization
from .analysis.simulate import Trajectory, integration_options
from .analysis.inputs import InputTable      # u(t) tabulated, for Model.simulate(inputs=...)
from .app.catalogue import load, model_names
from .app.export import generate_c, write_fmu   # C and FMU of a Model object (the CLI's generate, fmu)
from .app.montecarlo import montecarlo      # dispersion campaigns (dask is imported when one runs)
from .core.declarations import Option
from .core.version import __version__
from .core.budget import time_budget
from .core.errors import (BudgetExceededError, CompileError, CompilerNotFoundError, ConstraintError,
                          DomainError, FlexgenError,
                          ModelDefinitionError, NonFiniteError, OperatingPointError, SimulationError,
                          SingularMassMatrixError, UnknownNameError, UnsupportedModelError, ValueTypeError)
# kinematics
from .core.kinematics import (Frame, body_rates_from_euler, cherchas_attitude, dcm_from_euler,
                              dcm_from_quaternion, euler321_from_dcm, inertial_rates, modi_libration, rot,
                              rotating_frame_attitude, samin_spinning_frame, skew)
# continuum integrals and assumed-mode shapes, the deterministic Ritz solver
from .core.continuum import Domain, truncate
from .core.ritz import ritz_deterministic
from .core.shapes import ClampedFree, FreeFree, OrthoPolynomials, gram
# components
from .components.bodies import (add_point_mass, add_rigid_body, inertia_conditions, massless_boom_tip,
                                point_inertia, point_mass_energy, point_velocity, rotational_energy)
from .components.free_system import (add_barycentric_correction, basilisk_hub, body_rate, centre_of_mass,
                                     inertia_tensor, translational_energy)
from .components.beam import Beam, Damping, Section, TipBody, add_beam
from .components.plate import Plate, add_plate
from .components.rotor import Rotor, add_rotor
from .components.damper import PendulumDamper, add_pendulum_damper
from .components.fuel import Fuel, add_fuel, cavity_moments, stokes_coefficient
from .components.arrays import (Appendage, DualSpinArrays, add_axial_preload, add_beam_arrays,
                                add_dual_spin_arrays, add_membrane_tension, add_modal_appendage,
                                dual_spin_array_data, pair_inertia, rod_moments)
from .components.frusa import frusa_equivalent_beam
from .components.mode_data import ModeData, load_mode_data
from .components.fe_body import FEBody, FEDamping, add_fe_body
from .components.fe_data import FEData, read_fe_native, write_fe_native
from .components.fe_readers import read_fe_abaqus, read_fe_dmig, read_fe_matrix_market
from .components.fe_build import fe_assemble, fe_beam, fe_point_mass
from .components.fe_plate import fe_plate
from .components.deploy import (PROFILES, Assembly, Deployment, MassCentreShift, Profile, deployment_profile,
                                mass_centre_shift, rigid_element, stowed_mass)
from .components.orbit import (INDEPENDENT, GravityGradient, KeplerOrbit, Libration, OrbitCoordinates,
                               add_libration, eccentric_from_mean, gravity_gradient, gravity_gradient_inertia,
                               to_true_anomaly, true_from_eccentric)
from .components.frames import FRAMES, add_frame_constraint, mean_frame_angles
# the public components check their arguments before registering anything
from .components.checks import checked as _checked
(add_rigid_body, add_point_mass, add_beam, add_plate, add_rotor, add_pendulum_damper, add_fuel,
 add_modal_appendage, add_beam_arrays, add_dual_spin_arrays, add_axial_preload, add_membrane_tension,
 add_barycentric_correction, add_libration, add_frame_constraint) = (
    _checked(f) for f in (add_rigid_body, add_point_mass, add_beam, add_plate, add_rotor, add_pendulum_damper,
                          add_fuel, add_modal_appendage, add_beam_arrays, add_dual_spin_arrays,
                          add_axial_preload, add_membrane_tension, add_barycentric_correction, add_libration,
                          add_frame_constraint))
# declarations read by analyses
from .analysis.nutation import NutationSpec
from .analysis.dualspin import C2Parity, gyrostat_nutation

__all__ = [
    # model, records, catalogue
    "Model", "Option", "Linearization", "Trajectory", "load", "model_names", "generate_c", "write_fmu", "__version__", "montecarlo",
    "InputTable", "integration_options",
    # errors
    "FlexgenError", "UnknownNameError", "ValueTypeError", "DomainError", "ModelDefinitionError",
    "BudgetExceededError", "time_budget",
    "OperatingPointError", "SingularMassMatrixError", "ConstraintError", "SimulationError",
    "NonFiniteError", "UnsupportedModelError", "CompilerNotFoundError", "CompileError",
    # kinematics
    "Frame", "skew", "rot", "dcm_from_euler", "dcm_from_quaternion", "euler321_from_dcm",
    "body_rates_from_euler", "inertial_rates", "rotating_frame_attitude", "samin_spinning_frame",
    "modi_libration", "cherchas_attitude",
    # continuum, shapes, Ritz
    "Domain", "truncate", "ritz_deterministic", "ClampedFree", "FreeFree", "OrthoPolynomials", "gram",
    # bodies and point masses, free systems
    "add_rigid_body", "add_point_mass", "rotational_energy", "point_velocity", "point_mass_energy",
    "point_inertia", "massless_boom_tip", "inertia_conditions", "translational_energy", "centre_of_mass",
    "body_rate", "inertia_tensor", "basilisk_hub", "add_barycentric_correction",
    # beams and plates
    "add_beam", "Beam", "Section", "Damping", "TipBody", "add_plate", "Plate",
    # dual-spin parts
    "add_rotor", "Rotor", "add_pendulum_damper", "PendulumDamper", "add_fuel", "Fuel", "cavity_moments",
    "stokes_coefficient",
    # solar arrays and modal appendages
    "add_modal_appendage", "Appendage", "ModeData", "load_mode_data", "add_axial_preload",
    "add_membrane_tension", "add_beam_arrays", "add_dual_spin_arrays", "DualSpinArrays",
    "dual_spin_array_data", "frusa_equivalent_beam", "pair_inertia", "rod_moments",
    # flexible bodies from finite-element data
    "add_fe_body", "FEBody", "FEDamping", "FEData", "read_fe_native", "write_fe_native", "read_fe_matrix_market",
    "read_fe_abaqus", "read_fe_dmig", "fe_beam", "fe_plate", "fe_assemble", "fe_point_mass",
    # deployment
    "Deployment", "Profile", "PROFILES", "deployment_profile", "stowed_mass", "Assembly", "MassCentreShift",
    "mass_centre_shift",
    "rigid_element",
    # orbit and gravity gradient
    "KeplerOrbit", "OrbitCoordinates", "INDEPENDENT", "add_libration", "Libration", "to_true_anomaly",
    "gravity_gradient", "gravity_gradient_inertia", "GravityGradient", "eccentric_from_mean", "true_from_eccentric",
    # reference frames (Samin 1975)
    "FRAMES", "add_frame_constraint", "mean_frame_angles",
    # declarations read by analyses
    "NutationSpec", "C2Parity", "gyrostat_nutation",
]
