"""Wind profiles from files (``[wind] profile``): CSV, Wyoming soundings, ERA5 and GRIB.

See :mod:`~airdropsim.scenario.profiles.load` (which reader, heights above ground),
:mod:`~airdropsim.scenario.profiles.data` (the :class:`WindProfile` every reader returns)
and :mod:`~airdropsim.scenario.profiles.uncertainty` (forecast errors); docs/weather.md.
"""
