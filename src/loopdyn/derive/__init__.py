"""Derivation layer (SymPy): constraints, kinematics, Kane's equations -> SymbolicModel."""
from .model import ConstraintReport, SymbolicModel, derive

__all__ = ["ConstraintReport", "SymbolicModel", "derive"]
