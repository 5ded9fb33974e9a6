#!/usr/bin/env python3
"""Writes the malformed-input corpus of tests/malformed.rs (run from this directory).

Each file breaks one rule of FORMATS.md section 1 (or 4) in one known place; the tests
assert the exact file, line, column and value the error must name. `missing-position.csv`
is good data whose second station skips frame position 3 (made by bench/gen_log.py):
    python3 ../../../bench/gen_log.py -o missing-position.csv --stations 2 --rate 10 \
        --tau 6 --turn 2 --spacing 5 --missing 2:3
"""
import random

META = "# gyrosurvey-log 1\n# latitude_deg = 61.2\n"
HEADER = "t_s,depth_m,frame_deg,gyro_dph,ax_g,ay_g,az_g,temp_c\n"
ROWS = ["%.2f,100.000,0.0000,5.4%d00,0.0001200,-0.0000400,0.9999100,31.20\n" % (0.01 * i, i) for i in range(6)]


def write(name, text, mode="w"):
    with open(name, mode) as f:
        f.write(text)


write("empty.csv", "")
write("header-only.csv", META + HEADER)
write("semicolons.csv", META + HEADER.replace(",", ";") + "".join(r.replace(",", ";") for r in ROWS))
write("missing-column.csv", META + "t_s,depth_m,frame_deg,gyro_dph,ax_g,az_g,temp_c\n"
      + "".join(",".join(r.split(",")[:5] + r.split(",")[6:]) for r in ROWS))
# Line 6 (the third row), column 4: gyro_dph.
bad = list(ROWS)
bad[2] = bad[2].replace("5.4200", "5.42x")
write("non-numeric.csv", META + HEADER + "".join(bad))
# Line 7, column 5: ax_g.
bad = list(ROWS)
bad[3] = bad[3].replace("0.0001200", "NaN")
write("nan.csv", META + HEADER + "".join(bad))
# Line 5, column 7: az_g.
bad = list(ROWS)
bad[1] = bad[1].replace("0.9999100", "-inf")
write("inf.csv", META + HEADER + "".join(bad))
# Line 8: t_s = 0.02 after 0.03.
bad = list(ROWS)
bad[4] = bad[4].replace("0.04,", "0.02,", 1)
write("time-backwards.csv", META + HEADER + "".join(bad))
# The last line (line 10) cut after four fields, no line end.
write("truncated.csv", META + HEADER + "".join(ROWS) + "0.06,100.000,0.0000,5.4")
# Random bytes: not a log at all.
rng = random.Random(20240601)
data = bytes(rng.randrange(256) for _ in range(4096))
assert data[0] not in b"#{" and b"\n" in data[:512]
write("garbage.bin", data, "wb")
write("unknown-field.cal.json", '{\n  "gyro_bias_dph": 2.5,\n  "gyro_bais_dph": 0.1\n}\n')
