#!/usr/bin/env python3
"""Writes the committed seed corpus fuzz/seeds/<target>/ (docs/FUZZING.md).

Drawn from the repository's own data (tests/data/, data/), cut to a few KB, plus hand-made
edge cases of each format. The frame-decoder seeds are encoded here (COBS, CRC-16/CCITT-FALSE,
the layouts of docs/PROTOCOL.md) so that the fuzzer starts from frames that check.
Run from the repository root: python3 fuzz/make-seeds.py
"""
import json, os, struct, shutil

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
OUT = os.path.join(ROOT, "fuzz", "seeds")
MAX = 4096  # bytes of a seed cut from a larger file


def src(path):
    with open(os.path.join(ROOT, path), "rb") as f:
        return f.read()


def cut(data, limit=MAX):
    """The first whole lines of `data` within `limit` bytes."""
    if len(data) <= limit:
        return data
    return data[: data.rfind(b"\n", 0, limit) + 1]


def put(target, name, data):
    d = os.path.join(OUT, target)
    os.makedirs(d, exist_ok=True)
    if isinstance(data, str):
        data = data.encode()
    with open(os.path.join(d, name), "wb") as f:
        f.write(data)


shutil.rmtree(OUT, ignore_errors=True)

# --- raw logs, CSV ---
put("log_csv", "demo-point.csv", cut(src("data/demo-point.csv")))
put("log_csv", "golden-continuous.csv", cut(src("tests/data/continuous/golden.csv")))
for bad in ["header-only", "inf", "missing-column", "nan", "non-numeric", "semicolons", "time-backwards", "truncated"]:
    put("log_csv", f"bad-{bad}.csv", src(f"tests/data/bad/{bad}.csv"))
put("log_csv", "bad-missing-position.csv", cut(src("tests/data/bad/missing-position.csv"), 2048))
put("log_csv", "garbage.bin", src("tests/data/bad/garbage.bin")[:512])
put("log_csv", "every-column.csv",
    "# gyrosurvey-log 1\n# latitude_deg = 61.2\n"
    "t_s,md_ft,frame_deg,gyro_rps,ax_mps2,ay_mps2,az_mps2,temp_c,mark,volts_v\n"
    "0.0,820.2,0.0,2.65e-5,0.001,-0.0004,9.806,31.2,,12.1\n"
    "0.01,820.2,90.0,2.65e-5,0.0013,-0.0003,9.806,31.2,\"stop, 1\",12.0\n"
    "\n# a comment after the header\n"
    "0.02, 820.2 ,180.0,-1E-5,+0.0013,-.0003,9.806,,\"say \"\"hi\"\"\",\n")
put("log_csv", "crlf-bom.csv",
    "\ufefft_s,gyro_dps,ax_g,ay_g,az_g\r\n0,0.0015,0,0,1\r\n1,0.0015,0,0,1\r\n2,0.0015,0,0,1")
put("log_csv", "cut-last-line.csv", "t_s,gyro_dph,ax_g,ay_g,az_g\n0,1,0,0,1\n1,1,0,0,1\n2,1,0,")

# --- raw logs, JSON Lines (the CSV demo's rows as objects) ---
def csv_to_jsonl(text, rows):
    lines = text.decode().splitlines()
    meta = {}
    i = 0
    while lines[i].startswith("#"):
        kv = lines[i][1:].split("=", 1)
        if len(kv) == 2:
            meta[kv[0].strip()] = kv[1].strip()
        i += 1
    keys = lines[i].split(",")
    out = [json.dumps({"meta": meta})]
    for line in lines[i + 1 : i + 1 + rows]:
        vals = line.split(",")
        out.append(json.dumps({k: (float(v) if v else None) for k, v in zip(keys, vals)}))
    return "\n".join(out) + "\n"

put("log_jsonl", "demo-point.jsonl", csv_to_jsonl(src("data/demo-point.csv"), 30))
put("log_jsonl", "golden-continuous.jsonl", csv_to_jsonl(src("tests/data/continuous/golden.csv"), 30))
put("log_jsonl", "edge-cases.jsonl",
    '# a comment line\n{"meta": {"latitude_deg": 61.2, "kind": "gyrosurvey-log 1", "n": null}}\n'
    '{"t_s": 0.0, "gyro_dph": 5.4, "ax_g": 0.0, "ay_g": 0.0, "az_g": 1.0, "mark": "a", "depth_m": 10}\n'
    '{"t_s": 0.1, "gyro_dph": 5.4, "ax_g": 0.0, "ay_g": 0.0, "az_g": 1.0, "mark": 3, "depth_m": null}\n'
    '\n{"t_s": 0.2, "gyro_dph": 5.4, "ax_g": 0.0, "ay_g": 0.0, "az_g": 1.0, "extra": [1, 2]}\n'
    '{"az_g": 1.0, "t_s": 0.3, "gyro_dph": "5.4", "ax_g": 0.0, "ay_g": 0.0}\n'
    '{"t_s": 0.2, "gyro_dph": 5.4, "ax_g": 1e400, "ay_g": 0.0, "az_g": 1.0}\n'
    '{"t_s": 0.5, "gyro_dph": 5.4, "ax_g": 0.0')

# --- position summaries ---
put("positions", "paper-table.positions.csv", src("data/paper/paper-table.positions.csv"))
put("positions", "ingest-form.positions.csv",
    "# gyrosurvey-positions 1\n# latitude_deg = 61.2\n# calibrated = yes\n"
    "station,md_m,position,t_s,frame_deg,gyro_dph,ax_g,ay_g,az_g,samples,duration_s\n"
    + "".join(f"1,250.000,{p},{20 + 45 * p}.000,{90 * (p - 1) % 360}.0000,{5.468 + p:.6f},0.00012000,-0.00004000,0.99991000,200,40.000\n" for p in range(1, 6))
    + "".join(f"2,280.500,{p},{300 + 45 * p}.000,,{3.1 - p:.6f},0.1,0.2,0.97,,\n" for p in (1, 2, 4, 5)))
put("positions", "feet-no-optional.positions.csv",
    "station,md_ft,position,t_s,gyro_dph,ax_g,ay_g,az_g,note\n"
    "1,1000,1,10,5,0,0,1,\"a, b\"\n1,1000,2,20,5,0,0,1,x\n3,1100,5,90,-5,0.5,0.5,0.7,\n")

# --- stations files ---
put("stations", "demo-point.stations.csv", src("data/demo-point.stations.csv"))
put("stations", "vystrinskoye-30.stations.csv", src("data/vystrinskoye-30.stations.csv"))
put("stations", "iscwsa1.stations.csv", cut(src("tests/data/iscwsa/iscwsa1.stations.csv"), 2048))
put("stations", "iscwsa3.stations.csv", cut(src("tests/data/iscwsa/iscwsa3.stations.csv"), 2048))
put("stations", "feet-toolface-vertical.stations.csv",
    "# well = 2\nmd_ft,inclination_deg,azimuth_deg,toolface_deg,tvd_published_ft\n"
    "0,0,,,0\n100,0.5,,12,99.9\n200,1.5,-10,-400,199\n300,180,720.5,,\"x, y\"\n")

# --- calibration files ---
put("calibration", "unknown-field.cal.json", src("tests/data/bad/unknown-field.cal.json"))
put("calibration", "full.cal.json", json.dumps({
    "gyro_bias_dph": 2.5, "gyro_scale": 1.0002, "gyro_g_sensitivity_dph_per_g": [0.4, -0.2, 0.1],
    "gyro_misalignment_deg": [0.05, -0.02], "accel_bias_g": [1e-4, -2e-4, 5e-5],
    "accel_scale": [1.0001, 0.9998, 1.0], "accel_misalignment": [[1, 0.001, 0], [-0.001, 1, 0], [0, 0, 1]],
    "frame_offset_deg": 0.3}, indent=1))
put("calibration", "bias-only.cal.json", '{"gyro_bias_dph": -1.0}')
put("calibration", "singular.cal.json", '{"accel_misalignment": [[1, 2, 3], [2, 4, 6], [0, 0, 1]], "accel_scale": [1, 0, 1]}')

# --- sensor files ---
put("sensor_file", "demo-point.sensor.json", src("data/demo-point.sensor.json"))
put("sensor_file", "full.sensor.json", json.dumps({
    "gyro_bias_dph": 3.0, "gyro_drift_dph_per_h": 1.0, "gyro_arw_dprh": 0.01,
    "gyro_bias_instability_dph": 0.02, "gyro_g_sensitivity_dph_per_g": [0.5, -0.3, 0.2],
    "gyro_g_sensitivity_residual_dph_per_g": 0.0, "accel_bias_g": 1e-4, "accel_scale": 1e-4,
    "accel_noise_g_rhz": 2e-5, "frame_position_error_deg": 0.05, "gyro_misalignment_deg": 0.02,
    "accel_misalignment_deg": 0.02, "tau_s": 40, "turn_time_s": 5, "sample_rate_hz": 100}, indent=1))
put("sensor_file", "bad.sensor.json", '{"tau_s": 0, "sample_rate_hz": -1,\n "gyro_arw_dprh": 1e999}')

# --- error models (and formulas) ---
for m in ["probe-point", "spe90408-example-1", "spe90408-example-3", "spe90408-example-6"]:
    put("error_model", f"{m}.model.json", src(f"data/models/{m}.model.json"))
put("error_model", "one-term.model.json", json.dumps({
    "metadata": {"short_name": "T"}, "parameters": {"inc_min": 0, "inc_max": 150},
    "terms": [{"name": "GB1", "value": 0.1, "units": "deg/hr", "propagation_mode": "Systematic",
               "depth_formula": "0", "inclination_formula": "-Inc ^ 2 ^ 0.5 + (((1)))",
               "azimuth_formula": "Sin(AzT) / (EarthRate * Cos(Latitude) * Cos(Inc))"}]}))
put("error_model", "formula.txt", "Sqr(Abs(x)) * -y ^ 2 / (1.5e-3 + Exp(Ln(z)) - .5E+7)")

# --- frames of the probe link ---
def crc16(data):
    crc = 0xFFFF
    for b in data:
        crc ^= b << 8
        for _ in range(8):
            crc = ((crc << 1) ^ 0x1021) & 0xFFFF if crc & 0x8000 else (crc << 1) & 0xFFFF
    return crc

assert crc16(b"123456789") == 0x29B1

def cobs(src_bytes):
    out, block = bytearray(), bytearray()
    for b in src_bytes:
        if b == 0:
            out += bytes([len(block) + 1]) + block
            block = bytearray()
        else:
            block.append(b)
            if len(block) == 254:
                out += b"\xff" + block
                block = bytearray()
    return bytes(out + bytes([len(block) + 1]) + block)

def frame(kind, seq, payload):
    body = bytes([kind]) + struct.pack("<H", seq) + payload
    return cobs(body + struct.pack("<H", crc16(body))) + b"\x00"

def text(s):
    return s.encode().ljust(16, b"\x00")[:16]

msgs = [
    (0x01, struct.pack("<H", 1)),
    (0x02, b""),
    (0x03, struct.pack("<Bf", 1, 1.5707964)),
    (0x04, struct.pack("<H", 100)),
    (0x05, b""),
    (0x81, struct.pack("<HHIH", 1, 1, 42, 400) + text("VRG-42") + text("fw 1.0") + text("cal 2026")),
    (0x82, struct.pack("<HQIffBHffHI", 2, 123456789, 42, 0.0, 1.57, 1, 100, 31.5, float("nan"), 0, 3)),
    (0x83, struct.pack("<HBI", 3, 0x04, 100)),
    (0x84, struct.pack("<HBB", 4, 0x03, 2)),
    (0x85, struct.pack("<HQfB", 5, 987654321, 3.14159, 0)),
    (0x86, struct.pack("<IQfffffffB", 7, 10000, 2.6e-5, 0.001, -0.002, 9.806, 0.0, 31.2, float("nan"), 1)),
    (0x87, struct.pack("<QHI", 5555, 2, 17)),
]
for kind, p in msgs:
    assert len(p) in (0, 2, 4, 5, 7, 14, 15, 39, 41, 58), (kind, len(p))
# The harness takes the first two bytes as the cut position and the push size.
stream = b"".join(frame(k, i, p) for i, (k, p) in enumerate(msgs))
put("frame_decoder", "every-message.bin", b"\x10\x07" + stream)
put("frame_decoder", "samples-with-noise.bin",
    b"\x03\x40" + b"\x00\x00" + b"".join(frame(0x86, 40 + i, struct.pack("<IQfffffffB", i, 10000 * i, 1e-5 * i, 0, 0, 9.8, 1.57 * i, 30, 250.0, 0)) for i in range(6))
    + b"\x05garbage\x00" + frame(0x87, 9, struct.pack("<QHI", 1, 1, 1))[:-3] + b"\x00" + b"\xff" * 300 + b"\x00" + frame(0x02, 0xFFFF, b""))
put("frame_decoder", "long-payload.bin", b"\x00\x01" + frame(0x90, 1, bytes(range(1, 251))) + frame(0x91, 2, bytes(250)))
put("frame_decoder", "raw-sample-payload.bin", bytes([0x86]) + msgs[10][1])
# --- one column of a log or a plain CSV (allan's reader); the first byte chooses the form
# (bit 0: JSON Lines) and the column (bits 1-2: gyro_dph, rate, ax_g, x) ---
put("column", "demo-gyro.csv", b"\x00" + cut(src("data/demo-point.csv")))
put("column", "demo-ax.jsonl", b"\x05" + cut(src("fuzz/seeds/log_jsonl/demo-point.jsonl")))
put("column", "rate-gaps.csv", b"\x02" + b"# note = gaps\nt_s,rate\n0,1.5\n1,\n2,NaN\n3,\"2.5\"\n4, -1e-3 \r\n")
put("column", "rate-no-time.csv", b"\x02" + b"rate\n" + b"".join(b"%.6e\n" % (1e-3 * (i % 7 - 3)) for i in range(200)))
put("column", "meta-first.jsonl", b"\x03" + b'{"meta": {"kind": "gyrosurvey-log 1", "rate_hz": "100"}}\n{"t_s": 0, "rate": 1}\n{"t_s": 0.01, "rate": null}\n{"t_s": 0.02}\n')
put("column", "open-quote.csv", b"\x06" + b"t_s,x,note\n0,1,\"a\n1,2,b\"\n")

# --- numbers as typed on a command line or written in a cell ---
for i, t in enumerate(["0", "-0", "1.5", " 2.5\t", "+1", ".5", "5.", "-12.345", "1e308", "1.7976931348623157e308",
                       "5e-324", "2.2250738585072014e-308", "1e400", "-1e-400", "nan", "inf", "-Infinity",
                       "9007199254740993", "0.1234567890123456789012", "1234567890123456789", "0.000015",
                       "0.0049999999999999999", "2.675", "1e16", "x", "", "1,5", "0x10"]):
    put("number", f"n{i:02}.txt", t)

print("seeds written under", OUT)
