"""Interfaces to files: model files (YAML), results (CSV/NPZ), sweeps' tables of designs (CSV) and
models of other tools (MJCF, URDF) through their own parsers."""
from .expressions import ExpressionError, parse
from .mjcf import load_mjcf
from .modelfile import ModelFileError, dumps, load, loads, save
from .pinocchio_model import from_pinocchio
from .urdf import load_urdf
from .results import read_csv, write_csv, write_npz
from .sweeps import read_table, write_table

__all__ = ["ExpressionError", "ModelFileError", "dumps", "from_pinocchio", "load", "load_mjcf", "load_urdf", "loads", "parse", "read_csv",
           "read_table", "save", "write_csv", "write_npz", "write_table"]
