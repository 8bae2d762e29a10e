"""Identification: estimating a mechanism's parameters from measurements (the paper's §4)."""
from .regressor import Regressor, linear_terms
from .base import BaseParameters, base_parameters, random_states
