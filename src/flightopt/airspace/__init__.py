"""Airspace constraints: closed and avoid areas (time- and level-dependent)
read from GeoJSON, and their effect on the plans of a routing grid
(docs/constraints.md)."""

from flightopt.airspace.areas import KINDS, Area, load, parse  # noqa: F401
from flightopt.airspace.model import Airspace, Via, band_length, build  # noqa: F401
