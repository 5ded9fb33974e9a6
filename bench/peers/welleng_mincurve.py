#!/usr/bin/env python3
"""The peer of `gyrosurvey trajectory`: minimum curvature with welleng.

    python3 welleng_mincurve.py IN.stations.csv OUT.csv

Reads md_m,inclination_deg,azimuth_deg with pandas, builds a welleng.survey.Survey
(degrees, metres, no error model: the minimum-curvature geometry only) and writes md,
inc, azi, north, east, tvd, dls as CSV. Timed as a whole process by bench/peers.py.
"""
import sys

import pandas as pd
import welleng as we


def main():
    src, out = sys.argv[1:3]
    df = pd.read_csv(src)
    md = df["md_m"].to_numpy()
    inc = df["inclination_deg"].to_numpy()
    azi = df["azimuth_deg"].to_numpy()
    s = we.survey.Survey(md=md, inc=inc, azi=azi, deg=True, unit="meters")
    res = pd.DataFrame({"md_m": md, "inclination_deg": inc, "azimuth_deg": azi, "north_m": s.n, "east_m": s.e,
                        "tvd_m": s.tvd, "dls_deg_30m": s.dls})
    res.to_csv(out, index=False, float_format="%.4f")


if __name__ == "__main__":
    main()
