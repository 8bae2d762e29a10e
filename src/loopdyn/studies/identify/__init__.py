"""Identification: estimating a mechanism's parameters from measurements (the paper's §4)."""
from .base import BaseParameters, base_parameters, random_states
from .data import Measurements, noise_gains, process
from .estimate import identify, output_error
from .regressor import Regressor, linear_terms
from .result import Identification
from .synthetic import measure

__all__ = ["BaseParameters", "Identification", "Measurements", "Regressor", "base_parameters", "identify",
           "linear_terms", "measure", "noise_gains", "output_error", "process", "random_states"]
from .excitation import Excitation, excitation, fourier, scaled_condition

__all__ += ["Excitation", "excitation", "fourier", "scaled_condition"]
from .inertial import inertial_mechanism, standard_names

__all__ += ["inertial_mechanism", "standard_names"]
