"""Weather: forecast input (GRIB2, NetCDF, zarr) and 4D interpolation.

>>> from flightopt import weather
>>> wx = weather.load()                      # the embedded GFS forecast
>>> T, U, V = wx.interp(51.5, -1.0, 25000.0, wx.time_s[0])
"""

from flightopt.weather.grid import WeatherGrid, embedded_forecast_path, from_xarray, load, members, to_epoch_s

__all__ = ["WeatherGrid", "load", "from_xarray", "embedded_forecast_path", "to_epoch_s", "members"]
