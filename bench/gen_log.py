#!/usr/bin/env python3
"""Writes a synthetic point-survey raw log (FORMATS.md section 1) for the ingest benchmark.

Stations every --spacing metres; at each the frame rests at 0, 90, 180, 270 and back to
0 deg for --tau seconds, turning in --turn seconds, and the probe moves at 1 m/s between
stations. The gyro reads the earth rate of METHOD.md section 2 (eq. 1) plus a bias and
white noise; the accelerometers read gravity with noise. Deterministic for a --seed.
Stations repeat down the well until the file reaches --mb megabytes (or --stations).

    python3 bench/gen_log.py -o /tmp/big.csv --mb 200
"""
import argparse
import math
import random
import sys

OMEGA_DPH = 15.041067


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("-o", "--output", required=True)
    ap.add_argument("--mb", type=float, default=None, help="stop after this many MB")
    ap.add_argument("--stations", type=int, default=None, help="stop after this many stations")
    ap.add_argument("--rate", type=float, default=100.0, help="sample rate, Hz")
    ap.add_argument("--tau", type=float, default=40.0, help="time at each position, s")
    ap.add_argument("--turn", type=float, default=5.0, help="time of a 90-degree turn, s")
    ap.add_argument("--spacing", type=float, default=30.0, help="station spacing, m")
    ap.add_argument("--latitude", type=float, default=61.2)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--missing", default=None, metavar="S:P",
                    help="station S (1-based) skips frame position P: the frame turns through it")
    a = ap.parse_args()
    skip = tuple(int(x) for x in a.missing.split(":")) if a.missing else None
    if a.mb is None and a.stations is None:
        a.stations = 10
    rng = random.Random(a.seed)
    lat = math.radians(a.latitude)
    # The accelerometers read local normal gravity (WGS-84 Somigliana) in units of standard
    # gravity, so the survey's gravity QC (against the same model) passes, as on a real probe.
    s2 = math.sin(lat) ** 2
    g = 9.7803253359 * (1 + 0.00193185265241 * s2) / math.sqrt(1 - 0.00669437999013 * s2) / 9.80665
    dt = 1.0 / a.rate
    limit = a.mb * 1e6 if a.mb is not None else float("inf")
    out = open(a.output, "w", buffering=1 << 20)
    out.write("# gyrosurvey-log 1\n# latitude_deg = %s\n# probe = bench generator\n" % a.latitude)
    out.write("# mode = point\n# tau_s = %s\n# sample_rate_hz = %s\n" % (a.tau, a.rate))
    out.write("t_s,depth_m,frame_deg,gyro_dph,ax_g,ay_g,az_g,temp_c\n")
    state = {"t": 0.0, "bytes": 0}
    gauss = rng.gauss

    def emit(depth, frame_deg, A, th, tf):
        psi = math.radians(tf + frame_deg)
        sA, cA, st, ct, sp, cp = math.sin(A), math.cos(A), math.sin(th), math.cos(th), math.sin(psi), math.cos(psi)
        wx = OMEGA_DPH * (math.sin(lat) * st * sp - math.cos(lat) * (sA * cp - cA * ct * sp))
        row = "%.4f,%.3f,%.4f,%.4f,%.7f,%.7f,%.7f,%.2f\n" % (
            state["t"], depth, frame_deg % 360.0, wx + 3.0 + gauss(0.0, 0.6),
            g * st * sp + gauss(0.0, 2e-4), g * st * cp + gauss(0.0, 2e-4), g * ct + gauss(0.0, 2e-4), 31.2)
        out.write(row)
        state["bytes"] += len(row)
        state["t"] += dt

    n = 0
    depth = 100.0
    while state["bytes"] < limit and (a.stations is None or n < a.stations):
        A = rng.uniform(0, 2 * math.pi)
        th = math.radians(rng.uniform(0, 60))
        tf = rng.uniform(0, 360)
        frame = 0.0
        for k in range(5):
            if skip != (n + 1, k + 1):
                for _ in range(int(a.tau * a.rate)):
                    emit(depth, frame, A, th, tf)
            if k < 4:
                step = 90.0 if k < 3 else -270.0
                m = int(a.turn * a.rate * abs(step) / 90.0)
                for _ in range(m):
                    frame += step / m
                    emit(depth, frame, A, th, tf)
                frame = round(frame)
        m = int(a.spacing * a.rate)  # 1 m/s
        for _ in range(m):
            depth += a.spacing / m
            emit(depth, frame, A, th, tf)
        n += 1
    out.close()
    print("%s: %d stations, %.1f MB" % (a.output, n, state["bytes"] / 1e6), file=sys.stderr)


if __name__ == "__main__":
    main()
