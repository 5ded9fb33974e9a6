#!/usr/bin/env python3
"""Writes a synthetic stations file (FORMATS.md section 3) for the trajectory benchmark.

usage: gen_stations.py N OUT.csv [SEED]

A smooth, deterministic well: stations every 1 m, inclination wandering between 0 and
120 deg, azimuth turning slowly all the way round (and wrapping), angles to 0.01 deg.
"""
import math
import random
import sys


def main():
    n = int(sys.argv[1])
    out = sys.argv[2]
    rng = random.Random(int(sys.argv[3]) if len(sys.argv) > 3 else 1)
    inc, azi, d_inc, d_azi = 0.0, 0.0, 0.0, 0.0
    with open(out, "w") as f:
        f.write("md_m,inclination_deg,azimuth_deg\n")
        lines = []
        for i in range(n):
            # Round first, then wrap: 359.999 must be written 0.00, not 360.00 (peers refuse 360).
            lines.append(f"{i:.1f},{inc:.2f},{round(azi % 360.0, 2) % 360.0:.2f}\n")
            # Curvature changes slowly: a random walk in the build and turn rates.
            d_inc = max(-0.2, min(0.2, d_inc + rng.gauss(0.0, 0.01)))
            d_azi = max(-0.3, min(0.3, d_azi + rng.gauss(0.0, 0.01)))
            inc = min(120.0, max(0.0, inc + d_inc))
            if inc in (0.0, 120.0):
                d_inc = -d_inc
            azi += d_azi
            if len(lines) == 10000:
                f.writelines(lines)
                lines.clear()
        f.writelines(lines)


if __name__ == "__main__":
    main()
