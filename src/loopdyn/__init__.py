"""loopdyn: dynamics of parallel robots and closed-loop mechanisms (homogeneous
transformations, redundant coordinates, Kane's method)."""
from . import control, examples
from .compile import NumericModel, compile
from .derive import ConstraintReport, SymbolicModel, derive
from .errors import (AssemblyError, InconsistentStateError, LimitError, LoopdynError, ModelError,
                     SingularConfigurationError, UnderactuatedError)
from .io import (ExpressionError, ModelFileError, from_mujoco, from_pinocchio, load, load_mjcf, load_urdf, save,
                 save_mjcf)
from .io.export_c import export_c
from .mechanism import Mechanism
from .solve import (Approach, Dexterity, Jacobians, Singularities, SingularityReport, characteristic_length, dexterity,
                    global_conditioning_index, jacobians, singularities, singularity,
                    InitialState, InverseDynamicsResult, KinematicsResult, MobilityReport, Partition, Reactions,
                    SimulationResult, reaction_forces, reactions,
                    accelerations, assemble, assemble_designs, choose_independent, initial_state, forward_dynamics, inverse_dynamics, inverse_kinematics,
                    mobility, partition, simulate, velocities, Workspace, workspace)
from .studies import Optimum, grid, latin_hypercube, optimize, sweep, task
from .studies.identify import (BaseParameters, Excitation, Identification, Measurements, Regressor, base_parameters,
                               excitation, identify)
from .trajectory import Trajectory, quintic
from .transforms import Transform, rot, rot_x, rot_y, rot_z, trans

__version__ = "0.1.0"
__all__ = [
    "Approach", "Dexterity", "Jacobians", "Singularities", "SingularityReport", "characteristic_length", "dexterity",
    "global_conditioning_index", "jacobians", "singularities", "singularity",
    "InitialState", "initial_state", "InverseDynamicsResult", "KinematicsResult", "MobilityReport", "Partition", "SimulationResult",
    "Trajectory", "accelerations", "assemble", "assemble_designs", "forward_dynamics", "choose_independent", "inverse_dynamics",
    "inverse_kinematics", "mobility", "partition", "quintic", "simulate", "velocities",
    "LimitError", "Reactions", "reaction_forces", "reactions", "Workspace", "workspace",
    "ExpressionError", "ModelFileError", "export_c", "from_mujoco", "from_pinocchio", "load", "load_mjcf", "load_urdf", "save", "save_mjcf",
    "BaseParameters", "Excitation", "Identification", "Measurements", "Regressor", "base_parameters", "excitation",
    "identify",
    "AssemblyError", "ConstraintReport", "InconsistentStateError", "LoopdynError", "Mechanism", "ModelError", "NumericModel",
    "SingularConfigurationError", "SymbolicModel", "Transform", "UnderactuatedError", "compile",
    "control", "derive", "examples", "grid", "latin_hypercube", "Optimum", "optimize", "sweep", "task", "rot", "rot_x", "rot_y", "rot_z", "trans",
]
