"""Interfaces to files: model files (YAML) and results (CSV/NPZ)."""
from .expressions import ExpressionError, parse
from .modelfile import ModelFileError, dumps, load, loads, save
from .results import read_csv, write_csv, write_npz

__all__ = ["ExpressionError", "ModelFileError", "dumps", "load", "loads", "parse", "read_csv", "save",
           "write_csv", "write_npz"]
