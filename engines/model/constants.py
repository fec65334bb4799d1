"""Physical constants and unit conversions, each defined once (SI units)."""

SECONDS_PER_YEAR = 365.25 * 86400.0   # Julian year [s]
RHO_AIR = 1.2                         # air density [kg/m^3] (sea level, 15 C)
