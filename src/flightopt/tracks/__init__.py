"""Recorded flight tracks: readers, cleaning, and the reference-plan geometry
(METHOD.md section 8).

Readers (:func:`read`) detect the format from the file:

* Flightradar24 JSON (``result.response.data.flight.track``, as the
  ``traffic`` package's samples);
* CSV with columns ``time`` (ISO-8601 UTC or epoch seconds), ``lat``,
  ``lon``, ``alt_ft`` and optionally ``gs_kt``, ``heading``;
* OpenSky / ``traffic`` style CSV or parquet: ``timestamp``, ``latitude``,
  ``longitude`` and ``altitude`` [ft] (``traffic``), or ``time``, ``lat``,
  ``lon`` and ``baroaltitude`` / ``geoaltitude`` [m] (OpenSky state vectors).

:func:`clean` applies METHOD.md's rules and reports every change:
duplicates and times going backwards are dropped, so are points whose
position implies an impossible ground speed or turn for an airliner;
mid-flight altitude-0 points (positions estimated without receiver coverage)
keep their position and take the altitude of the valid points on both sides
when they agree (else linear in time between them); gaps longer than 10
minutes are reported (the great circle between their ends is the route).

Units: times in s since the Unix epoch, positions in deg, altitudes in ft
(the recorded pressure altitude), ground speed in kt: the track is the
aviation edge; the geometry helpers return metres.

The package, one concern per module: :mod:`~flightopt.tracks.model` (the
``Track`` type and the thresholds), :mod:`~flightopt.tracks.readers`,
:mod:`~flightopt.tracks.cleaning`, :mod:`~flightopt.tracks.analysis` and
:mod:`~flightopt.tracks.reference` (the 5 NM reference route).
"""

from flightopt import geo  # noqa: F401  (tracks.geo: the geodesics the reference route uses)
from flightopt.tracks.analysis import altitude_steps, cut_points, info, level_segments
from flightopt.tracks.cleaning import clean, gaps_of
from flightopt.tracks.model import (AIRBORNE_FT, CUT_FT, GAP_S, LEVEL_MIN_S, LEVEL_TOL_FT, MAX_GS_KT, MAX_TURN_DEG_S,
                                    Track)
from flightopt.tracks.readers import TABLE_FORMATS, from_dataframe, read
from flightopt.tracks.reference import (ReferenceRoute, five_nm_waypoints, max_deviation_nm, point_along,
                                        reference_route)

__all__ = ["Track", "read", "from_dataframe", "TABLE_FORMATS", "clean", "gaps_of", "cut_points", "level_segments",
           "altitude_steps", "info", "five_nm_waypoints", "point_along", "ReferenceRoute", "reference_route",
           "max_deviation_nm", "GAP_S", "MAX_GS_KT", "MAX_TURN_DEG_S", "AIRBORNE_FT", "LEVEL_TOL_FT", "LEVEL_MIN_S",
           "CUT_FT"]
