"""flightopt: flight plans that minimise total cost in real forecast weather.

The package is organised by physical concern (see docs/architecture.md):
``atmosphere`` (ISA and airspeeds), ``weather`` (GRIB/NetCDF input, 4D
interpolation), ``errors`` (typed exceptions) and ``cli``.
"""

from flightopt._version import __version__  # noqa: E402
from flightopt.api import plan_flight, rta_options  # noqa: E402  (the one-call API)

__all__ = ["plan_flight", "rta_options", "__version__"]
