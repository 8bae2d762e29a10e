"""Write the packaged model files from the example functions: ``python -m loopdyn.examples``."""
from ..io import save
from . import CATALOGUE, path

for name, build in CATALOGUE.items():
    print(save(build(), path(name)))
