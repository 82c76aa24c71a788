"""Effects that scenarios compose onto a plant: saturation, disturbances (and later faults, delays, noise).

Each effect is a small object (or pure function) that works batch-first on arrays of shape ``(N, m)``.
Random effects draw their per-copy parameters in ``reset(rngs, rows)`` from one generator per copy, so copy
``i`` of a vector env and a single env seeded alike see the same draws.
"""

from uavgym.effects.disturbances import SinusoidalDisturbance
from uavgym.effects.saturation import saturate, saturated

__all__ = ["SinusoidalDisturbance", "saturate", "saturated"]
