#!/usr/bin/env python3
"""Summarises the runs of scripts/fleet_bench.sh: one line per run.

Each run directory is a launch_scripts/fleet_demo.sh output: the learner's log
and, per gripper, error_curve.csv (trial,error,jammed). A jam run's last
gripper jams after trial JAM; the solo run is that gripper's stream (same
seed) on a learner of its own.

Usage: fleet_summary.py OUT_DIR JAM
"""

import csv
import re
import sys
from pathlib import Path

RAISED = re.compile(r"departed from the fleet: (\S+), .*; raised at its trial (\d+)")
# Recovered: every later checkpoint's error at most this. One level for the
# fleet's gripper and its solo learner, whose pre-jam errors differ (the solo
# one learned from a quarter of the trials).
RECOVERED_AT = 0.05
# Errors are compared over this many trials after the jam.
AFTER_JAM = 1000


def curve(path):
    with open(path, newline="") as f:
        return [(int(r["trial"]), float(r["error"])) for r in csv.DictReader(f)]


def mean(values):
    return sum(values) / len(values) if values else float("nan")


def split(points, jam):
    before = [e for t, e in points if t <= jam]
    after = [(t, e) for t, e in points if t > jam]
    return before, after


def recovery(points, jam):
    """Trials after the jam until every later checkpoint's error is at most
    RECOVERED_AT; None if never."""
    since = None
    for t, e in split(points, jam)[1]:
        if e > RECOVERED_AT:
            since = None
        elif since is None:
            since = t
    return None if since is None else since - jam


def raises(log_path):
    return [(m.group(1), int(m.group(2))) for m in RAISED.finditer(Path(log_path).read_text())]


def grippers(run):
    return sorted(run.glob("gripper_*"), key=lambda p: int(p.name.split("_")[1]))


def jam_run(run, jam, solo):
    dirs = grippers(run)
    jammed = dirs[-1].name
    deltas = []
    for d in dirs[:-1]:
        before, after = split(curve(d / "error_curve.csv"), jam)
        deltas.append((mean([e for _, e in after]) - mean(before), max(e for _, e in after) - mean(before)))
    own = curve(dirs[-1] / "error_curve.csv")
    found = raises(run / "feasibility_node.log")
    detected = [t - jam for s, t in found if s == jammed and t > jam]
    false = [s for s, _ in found if s != jammed]

    def after(points):
        errors = [e for t, e in points if jam < t <= jam + AFTER_JAM]
        return f"peak {max(errors):.3f}, mean {mean(errors):.4f} over {AFTER_JAM} trials, at most {RECOVERED_AT} after {recovery(points, jam)}"

    print(
        f"{run.name}: healthy mean error after minus before {min(d for d, _ in deltas):+.4f} to "
        f"{max(d for d, _ in deltas):+.4f}, worst checkpoint {max(w for _, w in deltas):+.4f}; "
        f"{jammed} detected after {detected[0] if detected else 'never'} of its jammed trials; "
        f"after the jam {after(own)} (solo learner: {after(solo)}); "
        f"false alarms {len(false)}"
    )
    return bool(detected) and not false


def healthy_run(run):
    found = raises(run / "feasibility_node.log")
    trials = sum(curve(d / "error_curve.csv")[-1][0] for d in grippers(run))
    print(f"{run.name}: healthy fleet, {trials} trials, false alarms {len(found)}" + (f" {found}" if found else ""))
    return not found


def main():
    out, jam = Path(sys.argv[1]), int(sys.argv[2])
    failed = out / "failed_runs"
    ok = not failed.exists()
    if not ok:
        print(failed.read_text(), end="")
    skip = failed.read_text().split() if failed.exists() else []
    for run in sorted(out.glob("jam_*")):
        if f"{run.name}:" in skip:
            continue
        solo = out / f"solo_{run.name.split('_')[1]}" / "gripper_0" / "error_curve.csv"
        if not solo.exists():
            print(f"{run.name}: its solo run is missing ({solo})")
            ok = False
            continue
        ok &= jam_run(run, jam, curve(solo))
    for run in sorted(out.glob("healthy_*")):
        if f"{run.name}:" not in skip:
            ok &= healthy_run(run)
    sys.exit(0 if ok else 1)


if __name__ == "__main__":
    main()
