"""Interfaces to files: model files (YAML), results (CSV/NPZ) and sweeps' tables of designs (CSV)."""
from .expressions import ExpressionError, parse
from .modelfile import ModelFileError, dumps, load, loads, save
from .results import read_csv, write_csv, write_npz
from .sweeps import read_table, write_table

__all__ = ["ExpressionError", "ModelFileError", "dumps", "load", "loads", "parse", "read_csv", "read_table", "save",
           "write_csv", "write_npz", "write_table"]
