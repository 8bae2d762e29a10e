"""Studies: many runs of the solvers.  Design sweeps and optimisation over tables of
parameters, in-process or on Dask (here), and parameter identification from measurements
(:mod:`loopdyn.studies.identify`)."""
from .designs import grid, latin_hypercube
from .optimize import Optimum, optimize
from .sweep import sweep
from .tasks import TASKS, task

__all__ = ["Optimum", "TASKS", "grid", "latin_hypercube", "optimize", "sweep", "task"]
