"""Interfaces to files: results (CSV/NPZ)."""
from .results import read_csv, write_csv, write_npz

__all__ = ["read_csv", "write_csv", "write_npz"]
