"""jumpsim: physics-based generator of realistic human vertical jumps.

A 3D neuro-musculo-skeletal model (9 segments, 20 DOF, 26 Hill muscles, exponential foot-ground
springs, passive joint moments) simulated in MuJoCo with the package's own native plugin.
"""
from jumpsim import native as _native

__version__ = "0.1.0"

_native.load()  # the plugin must be registered before any jumpsim model compiles
