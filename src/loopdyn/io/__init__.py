"""Interfaces to files: model files (YAML), results (CSV/NPZ), MJCF import through Pinocchio."""
from .expressions import ExpressionError, parse
from .mjcf import load_mjcf
from .modelfile import ModelFileError, dumps, load, loads, save
from .pinocchio_model import from_pinocchio
from .results import read_csv, write_csv, write_npz

__all__ = ["ExpressionError", "ModelFileError", "dumps", "from_pinocchio", "load_mjcf", "load", "loads", "parse", "read_csv", "save",
           "write_csv", "write_npz"]
