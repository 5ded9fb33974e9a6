#!/usr/bin/env python3
"""The peer of `gyrosurvey allan --kind oadev`: what a user of allantools writes.

    python3 allantools_oadev.py IN.csv octave|all OUT.csv

Reads the `t_s,gyro_dph` CSV with pandas (the fast C reader, not np.loadtxt), takes the
sample rate from the time column as `allan` does, runs allantools.oadev on the rate data
(data_type="freq") and writes tau_s,oadev_dph. Timed as a whole process by bench/peers.py.
"""
import sys

import allantools
import numpy as np
import pandas as pd


def main():
    src, taus, out = sys.argv[1:4]
    df = pd.read_csv(src)
    t = df["t_s"].to_numpy()
    y = df["gyro_dph"].to_numpy()
    rate = (len(t) - 1) / (t[-1] - t[0])
    tau, dev, _err, _n = allantools.oadev(y, rate=rate, data_type="freq", taus=taus)
    np.savetxt(out, np.column_stack([tau, dev]), delimiter=",", header="tau_s,oadev_dph", comments="", fmt="%.10g")


if __name__ == "__main__":
    main()
