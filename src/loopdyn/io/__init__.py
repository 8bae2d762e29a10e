"""Interfaces to files: model files (YAML), results (CSV/NPZ), sweeps' tables of designs (CSV) and
models of other tools (MJCF, URDF) through their own parsers."""
from .expressions import ExpressionError, parse
from .mjcf import load_mjcf
from .modelfile import ModelFileError, dumps, load, loads, save
from .mujoco_model import from_mujoco, save_mjcf
from .pinocchio_model import from_pinocchio
from .results import read_csv, write_csv, write_npz
from .sweeps import read_table, write_table
from .urdf import load_urdf

__all__ = ["ExpressionError", "ModelFileError", "dumps", "from_mujoco", "from_pinocchio", "load", "load_mjcf",
           "load_urdf", "loads", "parse", "read_csv", "read_table", "save", "save_mjcf", "write_csv", "write_npz",
           "write_table"]
