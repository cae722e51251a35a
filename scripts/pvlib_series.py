"""Times pvlib's vectorised NREL SPA (spa_python, how='numpy') on the series `daylit bench sun`
wrote, and compares its zenith and azimuth with daylit's output for the same rows.

Usage: python3 pvlib_series.py INPUT.csv DAYLIT_OUTPUT.csv REPEATS
Prints one JSON object: seconds (median), us_per_point, worst_zenith_deg, worst_azimuth_deg.
"""
import json
import sys
import time

import numpy as np
import pandas as pd
import pvlib


def main():
    source, daylit, repeats = sys.argv[1], sys.argv[2], int(sys.argv[3])
    rows = pd.read_csv(source)
    times = pd.DatetimeIndex(pd.to_datetime(rows["timestamp_utc"], utc=True))
    lat, lon, elev = rows["latitude"][0], rows["longitude"][0], rows["elevation_m"][0]
    pressure = rows["pressure_hPa"][0] * 100.0
    temperature, delta_t = rows["temperature_C"][0], rows["delta_t"][0]
    seconds = []
    for _ in range(repeats):
        start = time.perf_counter()
        result = pvlib.solarposition.spa_python(
            times, lat, lon, altitude=elev, pressure=pressure, temperature=temperature,
            delta_t=delta_t, how="numpy")
        seconds.append(time.perf_counter() - start)
    ours = pd.read_csv(daylit)
    zenith = np.abs(result["zenith"].to_numpy() - ours["zenith"].to_numpy())
    azimuth = np.abs((result["azimuth"].to_numpy() - ours["azimuth"].to_numpy() + 180.0) % 360.0 - 180.0)
    median = float(np.median(seconds))
    print(json.dumps({
        "seconds": median,
        "us_per_point": median / len(times) * 1e6,
        "worst_zenith_deg": float(zenith.max()),
        "worst_azimuth_deg": float(azimuth.max()),
    }))


if __name__ == "__main__":
    main()
