#!/usr/bin/env python3
"""The peer of `gyrosurvey trajectory`: minimum curvature with wellpathpy.

    python3 wellpathpy_mincurve.py IN.stations.csv OUT.csv

Reads md_m,inclination_deg,azimuth_deg with pandas (wellpathpy's own read_csv is
np.loadtxt, several times slower; pandas is the generous choice), computes the
minimum-curvature positions with wellpathpy.deviation(...).minimum_curvature() and
writes md, inc, azi, north, east, tvd, dls as CSV (the columns `trajectory` writes,
less the vertical section). Timed as a whole process by bench/peers.py.
"""
import sys

import pandas as pd
import wellpathpy as wp


def main():
    src, out = sys.argv[1:3]
    df = pd.read_csv(src)
    md = df["md_m"].to_numpy()
    inc = df["inclination_deg"].to_numpy()
    azi = df["azimuth_deg"].to_numpy()
    pos = wp.deviation(md=md, inc=inc, azi=azi).minimum_curvature(course_length=30)
    res = pd.DataFrame({"md_m": md, "inclination_deg": inc, "azimuth_deg": azi, "north_m": pos.northing,
                        "east_m": pos.easting, "tvd_m": pos.depth, "dls_deg_30m": pos.dls})
    res.to_csv(out, index=False, float_format="%.4f")


if __name__ == "__main__":
    main()
