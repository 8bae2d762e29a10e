"""Inputs on the compiled path of :func:`~loopdyn.simulate`: tables of inputs and tracking
controllers, all evaluated inside the compiled integrator (no Python per step)."""
from .feedback import Feedback, computed_torque, driven_coordinates, pd
from .piecewise import Piecewise, hermite, interpolate
from .table import Tabulated, inputs_from_csv, tabulated

__all__ = ["Feedback", "Piecewise", "Tabulated", "computed_torque", "driven_coordinates", "hermite", "inputs_from_csv",
           "interpolate", "pd", "tabulated"]
