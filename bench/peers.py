#!/usr/bin/env python3
"""Peer benchmarks in one run (issue #8): gyrosurvey against allantools, wellpathpy and welleng.

Run it through bench/peers.sh, which builds the release binary and installs the peers into a
throwaway venv; this driver does the measuring:

    python3 bench/peers.py --bin target/release/gyrosurvey --work DIR [--runs 5]
                           [--only CASE,...] [--runs-case CASE=N ...] [--md OUT.md] [--json OUT.json]

Every case runs the same generated input file through our command and through each peer's
script (bench/peers/*.py: what a user of that library writes: read the CSV with pandas, call
the library, write a CSV). What is timed is the whole process, start to exit, as a user waits
for it: interpreter start and imports, reading, computing and writing included.

Runs are taken in pairs: run i of ours and run i of the peer back to back (the order alternates
from one pair to the next, so a drift in the machine's load falls on both), and the speed-up of
each pair (theirs / ours) is computed pair by pair. The table gives the median wall time of each
side, the median of the pair ratios, and the load average around the case. Before timing, one
untimed run of each side warms the page cache and the interpreter's bytecode cache (skipped for
a peer in a case marked slow, where one run takes tens of minutes). The first result of every
side is checked against ours (Allan deviations to 1e-5 relative at every common tau; north, east
and TVD to 2e-4 m at every station), so the sides are known to do the same work.
"""
import argparse
import csv
import json
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))

# (case, kind, size, taus or None, peers, slow peers)
CASES = [
    ("allan_octave_1e6", "allan", 10**6, "octave", ["allantools"], []),
    ("allan_octave_1e7", "allan", 10**7, "octave", ["allantools"], []),
    ("allan_all_1e5", "allan", 10**5, "all", ["allantools"], []),
    ("trajectory_1e5", "trajectory", 10**5, None, ["wellpathpy", "welleng"], []),
    ("trajectory_1e6", "trajectory", 10**6, None, ["wellpathpy", "welleng"], []),
    # Last: one allantools run here is about ten minutes.
    ("allan_all_1e6", "allan", 10**6, "all", ["allantools"], ["allantools"]),
]

SIZE_NAME = {10**5: "1e5", 10**6: "1e6", 10**7: "1e7"}


def white_rate_file(work, n):
    """White rate noise, 3 deg/h at 100 Hz, seeded: `t_s,gyro_dph` (the raw log's names)."""
    path = os.path.join(work, f"white{SIZE_NAME[n]}.csv")
    if not os.path.exists(path):
        rng = np.random.default_rng(5)
        y = rng.normal(0.0, 3.0, n)
        t = np.arange(n) * 0.01
        tmp = path + ".part"
        np.savetxt(tmp, np.column_stack([t, y]), fmt=["%.2f", "%.6f"], delimiter=",", header="t_s,gyro_dph",
                   comments="")
        os.replace(tmp, path)
    return path


def stations_file(work, n):
    """A smooth generated well, one station a metre (bench/gen_stations.py)."""
    path = os.path.join(work, f"well{SIZE_NAME[n]}.stations.csv")
    if not os.path.exists(path):
        subprocess.run([sys.executable, os.path.join(HERE, "gen_stations.py"), str(n), path], check=True)
    return path


def timed(cmd):
    """Wall seconds, CPU seconds (user + system) and peak RSS in MiB of one whole process.

    The wall time is taken here; CPU and peak RSS come from /usr/bin/time, which starts the
    command from its own small process (a child forked from this Python would carry the
    driver's own resident pages into its peak RSS).
    """
    fd, stats = tempfile.mkstemp(prefix="peers-time-")
    os.close(fd)
    try:
        t0 = time.perf_counter()
        proc = subprocess.run(["/usr/bin/time", "-f", "%U %S %M", "-o", stats, *cmd], stdout=subprocess.DEVNULL,
                              stderr=subprocess.PIPE)
        wall = time.perf_counter() - t0
        if proc.returncode != 0:
            sys.exit(f"failed ({proc.returncode}): {' '.join(cmd)}\n{proc.stderr.decode(errors='replace')}")
        with open(stats) as f:
            user, system, kib = f.read().split()[-3:]
    finally:
        os.unlink(stats)
    return wall, float(user) + float(system), int(kib) / 1024.0


def read_columns(path, names):
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    return {n: np.array([float(r[n]) for r in rows]) for n in names}


def check_allan(ours, theirs):
    a = read_columns(ours, ["tau_s", "dev"])
    b = read_columns(theirs, ["tau_s", "oadev_dph"])
    common = {round(t, 9): d for t, d in zip(a["tau_s"], a["dev"])}
    worst, n = 0.0, 0
    for t, d in zip(b["tau_s"], b["oadev_dph"]):
        key = round(t, 9)
        if key in common:
            worst = max(worst, abs(common[key] - d) / d)
            n += 1
    if n == 0 or worst > 1e-5:
        sys.exit(f"allan outputs disagree: {n} common taus, worst relative difference {worst:.2e}")
    return f"{n} common taus (ours {len(a['tau_s'])}, theirs {len(b['tau_s'])}), worst relative difference {worst:.1e}"


def check_trajectory(ours, theirs):
    names = ["north_m", "east_m", "tvd_m"]
    a = read_columns(ours, names)
    b = read_columns(theirs, names)
    worst = max(float(np.max(np.abs(a[k] - b[k]))) for k in names)
    if len(a["north_m"]) != len(b["north_m"]) or worst > 2e-4:
        sys.exit(f"trajectory outputs disagree: worst {worst:.2e} m")
    return f"{len(a['north_m'])} stations, worst N/E/TVD difference {worst:.1e} m"


def commands(kind, path, taus, peer, bin_, work):
    out_ours = os.path.join(work, f"ours.{kind}.csv")
    out_theirs = os.path.join(work, f"{peer}.{kind}.csv")
    if kind == "allan":
        ours = [bin_, "allan", path, "--kind", "oadev", "--taus", taus, "--format", "csv", "-o", out_ours, "-q"]
        theirs = [sys.executable, os.path.join(HERE, "peers", "allantools_oadev.py"), path, taus, out_theirs]
    else:
        ours = [bin_, "trajectory", path, "--format", "csv", "-o", out_ours]
        theirs = [sys.executable, os.path.join(HERE, "peers", f"{peer}_mincurve.py"), path, out_theirs]
    return ours, theirs, out_ours, out_theirs


def versions(bin_):
    import importlib.metadata as md

    v = {}
    for p in ("allantools", "wellpathpy", "welleng", "numpy", "pandas", "scipy"):
        try:
            v[p] = md.version(p)
        except md.PackageNotFoundError:
            v[p] = "absent"
    v["python"] = platform.python_version()
    v["gyrosurvey"] = subprocess.run([bin_, "--version"], capture_output=True, text=True).stdout.strip()
    rev = subprocess.run(["git", "-C", HERE, "rev-parse", "--short", "HEAD"], capture_output=True, text=True)
    v["commit"] = rev.stdout.strip()
    v["rustc"] = subprocess.run(["rustc", "--version"], capture_output=True, text=True).stdout.strip()
    return v


def machine():
    model = "unknown"
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    model = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    return {"cpu": model, "cores": os.cpu_count(), "kernel": platform.release(),
            "memory_gib": round(os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES") / 2**30, 1)}


def run_case(case, args, log):
    name, kind, n, taus, peers, slow = case
    runs = args.runs_case.get(name, args.runs)
    path = white_rate_file(args.work, n) if kind == "allan" else stations_file(args.work, n)
    with open(path, "rb") as f:  # page cache
        while f.read(1 << 24):
            pass
    results = []
    for peer in peers:
        ours, theirs, out_ours, out_theirs = commands(kind, path, taus, peer, args.bin, args.work)
        load0 = os.getloadavg()[0]
        timed(ours)
        if peer not in slow:
            timed(theirs)
        o, t = [], []
        for i in range(runs):
            first_ours = i % 2 == 0
            for side in ((ours, o), (theirs, t)) if first_ours else ((theirs, t), (ours, o)):
                side[1].append(timed(side[0]))
            if i == 0:
                check = (check_allan if kind == "allan" else check_trajectory)(out_ours, out_theirs)
            log(f"  {name} {peer} pair {i + 1}/{runs}: ours {o[-1][0]:.3f} s, {peer} {t[-1][0]:.3f} s "
                f"({t[-1][0] / o[-1][0]:.1f}x), load {os.getloadavg()[0]:.2f}")
        load1 = os.getloadavg()[0]
        ratios = [b[0] / a[0] for a, b in zip(o, t)]
        results.append({
            "case": name, "peer": peer, "input": os.path.basename(path), "rows": n, "runs": runs,
            "ours_wall_s": [x[0] for x in o], "theirs_wall_s": [x[0] for x in t],
            "ours_median_s": statistics.median(x[0] for x in o), "theirs_median_s": statistics.median(x[0] for x in t),
            "ours_cpu_median_s": statistics.median(x[1] for x in o),
            "theirs_cpu_median_s": statistics.median(x[1] for x in t),
            "ours_peak_mib": max(x[2] for x in o), "theirs_peak_mib": max(x[2] for x in t),
            "speedup_median": statistics.median(ratios), "speedup_min": min(ratios), "speedup_max": max(ratios),
            "load_before": round(load0, 2), "load_after": round(load1, 2), "check": check,
            "ours_cmd": " ".join(os.path.basename(c) if c == args.bin else c for c in ours),
            "theirs_cmd": " ".join(theirs),
        })
        log(f"{name} vs {peer}: ours {results[-1]['ours_median_s']:.3f} s, {peer} "
            f"{results[-1]['theirs_median_s']:.3f} s, speed-up {results[-1]['speedup_median']:.1f}x; {check}")
    return results


def markdown(results, meta):
    lines = [
        f"Run {meta['date']} at {meta['versions']['commit']}; {meta['machine']['cpu']}, "
        f"{meta['machine']['cores']} cores, {meta['machine']['memory_gib']} GiB, Linux {meta['machine']['kernel']}.",
        "Versions: " + ", ".join(f"{k} {v}" for k, v in meta["versions"].items() if k != "commit") + ".",
        "",
        "| case | input | peer | runs | ours median (s) | peer median (s) | speed-up, median of pairs (min-max) "
        "| CPU ours / peer (s) | peak RSS ours / peer (MiB) | load before/after |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in results:
        lines.append(
            f"| {r['case']} | {r['input']} | {r['peer']} | {r['runs']} | {r['ours_median_s']:.3f} "
            f"| {r['theirs_median_s']:.3f} | **{r['speedup_median']:.1f}x** ({r['speedup_min']:.1f}-"
            f"{r['speedup_max']:.1f}) | {r['ours_cpu_median_s']:.2f} / {r['theirs_cpu_median_s']:.2f} "
            f"| {r['ours_peak_mib']:.0f} / {r['theirs_peak_mib']:.0f} | {r['load_before']} / {r['load_after']} |")
    return "\n".join(lines) + "\n"


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--bin", required=True, help="the gyrosurvey release binary")
    ap.add_argument("--work", required=True, help="a scratch directory for the inputs and outputs")
    ap.add_argument("--runs", type=int, default=5, help="timed pairs per case (default 5)")
    ap.add_argument("--only", default="", help="comma list of cases (default: all)")
    ap.add_argument("--runs-case", action="append", default=[], metavar="CASE=N",
                    help="pairs for one case, e.g. allan_all_1e6=1 (one allantools run there is ~30 min)")
    ap.add_argument("--md", help="write the Markdown table here")
    ap.add_argument("--json", help="write every measurement here")
    args = ap.parse_args()
    args.bin = os.path.abspath(args.bin)
    args.runs_case = {k: int(v) for k, v in (x.split("=", 1) for x in args.runs_case)}
    only = {c for c in args.only.split(",") if c}
    known = {c[0] for c in CASES}
    if only - known or set(args.runs_case) - known:
        sys.exit(f"unknown case in {sorted((only | set(args.runs_case)) - known)}; known: {sorted(known)}")

    def log(msg):
        print(msg, flush=True)

    meta = {"date": time.strftime("%Y-%m-%d %H:%M %Z"), "versions": versions(args.bin), "machine": machine()}
    log(json.dumps(meta))
    results = []
    for case in CASES:
        if not only or case[0] in only:
            results.extend(run_case(case, args, log))
            # Written after every case, so an interrupted run keeps what it measured.
            if args.md:
                with open(args.md, "w") as f:
                    f.write(markdown(results, meta))
            if args.json:
                with open(args.json, "w") as f:
                    json.dump({"meta": meta, "results": results}, f, indent=1)
    print(markdown(results, meta))


if __name__ == "__main__":
    main()
