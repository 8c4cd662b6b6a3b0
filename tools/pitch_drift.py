#!/usr/bin/env python3
"""What the forward filter's pitch does inside the outages of data/drive_0708,
against the smoothed solution, and whether the smoothed gyro biases follow
anything the IMU or the motion shows.

    sins navigate configs/real/drive_0708.toml --smooth --out out/smoothed
    python3 tools/pitch_drift.py out/smoothed

Reads DIR/forward.csv, DIR/nav.csv (smoothed), DIR/states.csv (smoothed),
DIR/outages.csv and the raw IMU log data/drive_0708/imu_1934.csv. Prints:

1. per outage, the forward pitch less the smoothed pitch (°) at each whole
   second, with the forward filter's pitch σ;
2. the correlation, over 1 s bins of the driving (45–525 s), of each
   smoothed gyro bias with the mean specific force and rate on each IMU axis,
   the variance (vibration) of the specific force and of each rate, and the
   speed; with the slope of each bias on each rate (% of that rate).

The IMU's time is mapped to the GNSS time of the scenario to a few ms
(the log starts 3.355 s after the first GNSS epoch; its clock runs 292 ppm
slow; the scenario's IMU time offset −0.2 s): enough for 1 s bins.
Standard library only.
"""

import csv
import math
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
IMU = ROOT / "data/drive_0708/imu_1934.csv"
IMU_START_S = 3.355
CLOCK_PPM = 292e-6
TIME_OFFSET_S = -0.2
DRIVING = (45, 525)


def read_csv(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def key(t):
    """A row's time as a key shared by files that may format it differently."""
    return round(float(t), 3)


def pitch_inside_outages(d):
    fwd = {key(r["t"]): r for r in read_csv(d / "forward.csv")}
    smo = read_csv(d / "nav.csv")
    print("per outage, at each whole second t: forward − smoothed pitch / forward pitch σ, °")
    for o in read_csv(d / "outages.csv"):
        a, b = float(o["start_s"]), float(o["end_s"])
        cells = []
        for r in smo:
            t = float(r["t"])
            if a <= t < b and abs(t - round(t)) < 1e-6 and key(t) in fwd:
                f = fwd[key(t)]
                dp = float(f["pitch_deg"]) - float(r["pitch_deg"])
                cells.append(f"{t:.0f}:{dp:+.2f}/{float(f['spitch_deg']):.2f}")
        print(f"outage {o['outage']} (smoothed: largest H error inside {float(o['max_h_m']):.2f} m): "
              + " ".join(cells))


def imu_bins():
    """The raw IMU rows in 1 s bins of the scenario's time. Rows that repeat
    the previous one exactly (the logger's re-reads, which the scenario
    drops) are dropped here too."""
    bins = {}
    with open(IMU) as f:
        t0 = None
        last = None
        for line in f:
            p = line.strip().split(",")
            if len(p) != 7:
                continue
            try:
                v = [float(x) for x in p]
            except ValueError:
                continue
            if v[:6] == last:
                continue
            last = v[:6]
            if t0 is None:
                t0 = v[6]
            t = (v[6] - t0) / 1000 * (1 + CLOCK_PPM) + IMU_START_S + TIME_OFFSET_S
            bins.setdefault(int(t), []).append(v)
    return bins


def mean(xs):
    return sum(xs) / len(xs)


def var(xs):
    m = mean(xs)
    return sum((x - m) ** 2 for x in xs) / len(xs)


def corr(a, b):
    ma, mb = mean(a), mean(b)
    sa = math.sqrt(sum((x - ma) ** 2 for x in a))
    sb = math.sqrt(sum((y - mb) ** 2 for y in b))
    return sum((x - ma) * (y - mb) for x, y in zip(a, b)) / (sa * sb)


def slope(x, y):
    mx, my = mean(x), mean(y)
    return sum((a - mx) * (b - my) for a, b in zip(x, y)) / sum((a - mx) ** 2 for a in x)


def bias_correlations(d):
    states, speed = {}, {}
    for r in read_csv(d / "states.csv"):
        states.setdefault(int(float(r["t"])), []).append(
            [float(r[k]) for k in ("bgx_dps", "bgy_dps", "bgz_dps")])
    for r in read_csv(d / "nav.csv"):
        speed.setdefault(int(float(r["t"])), []).append(
            math.hypot(float(r["vn_mps"]), float(r["ve_mps"])))
    names = ["fx", "fy", "fz", "wx", "wy", "wz", "var f", "var wx", "var wy", "var wz", "speed"]
    feats, biases = [], []
    for k, rows in sorted(imu_bins().items()):
        if not DRIVING[0] <= k <= DRIVING[1] or k not in states or k not in speed:
            continue
        cols = list(zip(*rows))
        feats.append([mean(cols[i]) for i in range(6)]
                     + [sum(var(cols[i]) for i in range(3))]
                     + [var(cols[i]) for i in range(3, 6)]
                     + [mean(speed[k])])
        biases.append([mean(c) for c in zip(*states[k])])
    print(f"\n{len(feats)} bins of 1 s; correlation of the smoothed gyro biases with:")
    print("        " + " ".join(f"{n:>7}" for n in names))
    for j, b in enumerate(["bgx", "bgy", "bgz"]):
        y = [x[j] for x in biases]
        print(f"{b:>7} " + " ".join(f"{corr([f[i] for f in feats], y):+7.2f}" for i in range(len(names))))
    print("slope of each bias on each rate, % of the rate:")
    for j, b in enumerate(["bgx", "bgy", "bgz"]):
        y = [x[j] for x in biases]
        print(f"{b:>7} " + " ".join(
            f"{names[i]} {100 * slope([f[i] for f in feats], y):+.2f}" for i in (3, 4, 5)))


def main():
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    d = Path(sys.argv[1])
    for name in ("forward.csv", "nav.csv", "states.csv", "outages.csv"):
        if not (d / name).is_file():
            sys.exit(f"{d / name} is missing: run `sins navigate … --smooth --out {d}` first")
    pitch_inside_outages(d)
    bias_correlations(d)


if __name__ == "__main__":
    main()
