"""Numeric solvers: functions of a NumericModel returning plain result objects."""
from .assembly import assemble
from .designs import assemble_designs
from .initial import InitialState, initial_state
from .direct import SimulationResult, forward_dynamics, simulate
from .inverse import InverseDynamicsResult, KinematicsResult, inverse_dynamics, inverse_kinematics
from .kinetostatics import (Approach, Dexterity, Jacobians, Singularities, SingularityReport, characteristic_length,
                            dexterity, global_conditioning_index, jacobians, singularities, singularity)
from .mobility import MobilityReport, mobility
from .partition import Partition, accelerations, choose_independent, partition, velocities
from .reactions import Reactions, reaction_forces, reactions
from .workspace import Workspace, workspace

__all__ = ["Approach", "Dexterity", "InitialState", "InverseDynamicsResult", "Jacobians", "KinematicsResult",
           "MobilityReport", "Partition", "Reactions", "SimulationResult", "Singularities", "SingularityReport",
           "Workspace", "accelerations", "assemble", "assemble_designs", "characteristic_length", "choose_independent", "dexterity",
           "forward_dynamics", "global_conditioning_index", "initial_state", "inverse_dynamics", "inverse_kinematics",
           "jacobians", "mobility", "partition", "reaction_forces", "reactions", "simulate", "singularities",
           "singularity", "velocities", "workspace"]
