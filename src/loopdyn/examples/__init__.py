"""Built-in mechanisms, one module each; every function returns a :class:`~loopdyn.Mechanism`."""
from .slider_crank import slider_crank

__all__ = ["slider_crank"]
