"""Typed exceptions. Every message is one line that names the problem.

The CLI prints ``error: <message>`` and exits with code 2 for any
:class:`FlightoptError`; the Python API raises the typed exception itself.
"""

from __future__ import annotations


class FlightoptError(Exception):
    """Base class of every error flightopt raises on bad input."""


class WeatherError(FlightoptError):
    """A forecast file cannot be used (missing, not GRIB, wrong grid, NaNs...)."""


class WeatherCoverageError(WeatherError):
    """A point lies outside the forecast's space or time coverage.

    Attributes
    ----------
    axis: name of the axis ("latitude", "longitude", "pressure", "time").
    value: the asked value, in the unit given in the message.
    covered: (low, high) covered range on that axis.
    """

    def __init__(self, axis: str, value, covered, unit: str, count: int = 1, total: int = 1):
        self.axis = axis
        self.value = value
        self.covered = covered
        self.unit = unit
        self.count = count
        self.total = total
        lo, hi = covered
        where = f" ({count} of {total} points)" if total > 1 else ""
        u = f" {unit}" if unit else ""
        super().__init__(
            f"{axis} {value}{u} is outside the forecast coverage "
            f"[{lo}, {hi}]{u}{where}; supply a forecast that covers it"
        )


class ScenarioError(FlightoptError):
    """A scenario file or field is invalid."""


class GridError(FlightoptError):
    """A routing grid cannot be built from the given settings."""


class AircraftError(FlightoptError):
    """An aircraft type, backend or operating point is invalid."""


class PlanError(FlightoptError):
    """A flight plan violates its template."""


class SimulationError(FlightoptError):
    """A flight simulation did not converge."""


class AirspaceError(FlightoptError):
    """An airspace file, area or via point is invalid, or closes the route."""


class TrackError(FlightoptError):
    """A recorded flight track cannot be read."""


class CheckpointError(FlightoptError):
    """A checkpoint cannot be used (missing, corrupt, or from another run)."""


class ResourceError(FlightoptError):
    """A scenario would need more memory or time than allowed."""
