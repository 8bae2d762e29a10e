"""Synthetic measurements: a motion computed by loopdyn with known parameters, read by sensors.

* an encoder or LVDT of resolution ``Δ`` reports ``Δ·round(x/Δ)`` (quantisation: an error
  uniform on ±Δ/2, standard deviation Δ/√12, for a signal that moves across many steps);
* a load cell or torque sensor adds Gaussian noise of standard deviation ``σ``.
"""
from __future__ import annotations

import numpy as np

from .data import Measurements


def measure(result, coordinates: dict, inputs: dict | None = None, seed: int = 0) -> Measurements:
    """Measurements of ``result`` (``t``, ``q``, ``coordinate_names``, and ``tau``, ``input_names``):
    ``coordinates`` {name: resolution Δ} quantised, ``inputs`` {name: σ} with Gaussian noise."""
    rng = np.random.default_rng(seed)
    names = list(result.coordinate_names)
    q = {c: d * np.round(result.q[:, names.index(c)] / d) if d else result.q[:, names.index(c)].copy()
         for c, d in coordinates.items()}
    tau = {}
    for a, sigma in (inputs or {}).items():
        x = result.tau[:, list(result.input_names).index(a)]
        tau[a] = x + sigma * rng.normal(size=x.shape)
    return Measurements(np.asarray(result.t, dtype=float), q, tau)
