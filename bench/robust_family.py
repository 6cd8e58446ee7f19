"""Robust correction on the whole mismatched-rig family (figures only, no pass/fail).

The full version of tests/host/test_robust_correction.py: the 24 seeded rigs of
tests/host/rigfamily.py (a third of them hydraulic, with flow asymmetry and
seal friction; on those every reference and the identification multisine is
scaled to the rig's capacity, the factor printed as "level"), all five references (multisine, pink, road, the slow
road with a pothole, the 0.2-100 Hz multisine) at 20 s, each rig identified
from the built-in 20 s multisine, then ilcrig's defaults: 3 model iterations
and 10 rig plays (no early stop). Prints, per case, the uncorrected fit and
every rig play, and the figures the acceptance asks for: rig 0 against the
uncorrected play, the median by rig 2, the worst case by rig 3, the largest
drop from one play to the next on the rigs without drift, and on the drifting
rigs each new drive against the previous drive replayed on the new plant.

    .venv/bin/python bench/robust_family.py [--rigs N] [--duration S] [--plays K]
                                            [--only rig01,rig11]
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests" / "host"))
import rigfamily as rf  # noqa: E402

from ilcrig import ilc, metrics, workflow  # noqa: E402

RATE_HZ = 1000.0


def run_rig(rig: rf.Rig, standard: dict[str, np.ndarray], plays: int) -> list[dict]:
    tmp = Path(tempfile.mkdtemp(prefix=f"family-{rig.name}-"))
    refs, scale = rf.scaled_references(rig, standard, tmp)
    u = rf.identification_stimulus(rig, tmp, RATE_HZ, 20.0)
    model = workflow.fit_model(u, rf.play(u, rig.plant_text(0), tmp), RATE_HZ)
    rows = []
    for key, r in refs.items():
        unc = metrics.fit(rf.play(r, rig.plant_text(0), tmp), r)
        drive = workflow.run_correction(r, model, None).drive
        corr = ilc.Corrector(r, model)
        fits, replays = [], []
        for k in range(plays):
            y = rf.play(drive, rig.plant_text(k), tmp)
            fits.append(corr.record(drive, y))
            if rig.drifts and k:
                replays.append(metrics.fit(rf.play(corr.drives[k - 1], rig.plant_text(k), tmp), r))
            drive = corr.next_drive()
        rows.append({"rig": rig, "key": key, "level": scale[key], "unc": unc, "fits": fits,
                     "replays": replays})
    return rows


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--rigs", type=int, default=24)
    ap.add_argument("--duration", type=float, default=20.0)
    ap.add_argument("--plays", type=int, default=10)
    ap.add_argument("--only", default="", help="comma-separated rig names, e.g. rig01,rig11")
    args = ap.parse_args()
    t0 = time.monotonic()
    rigs = rf.draw(args.rigs)
    if args.only:
        names = args.only.split(",")
        unknown = sorted(set(names) - {g.name for g in rigs})
        if unknown:
            ap.error(f"--only: no rig named {', '.join(unknown)} among the {len(rigs)} drawn")
        rigs = [g for g in rigs if g.name in names]
    refs = rf.references(RATE_HZ, args.duration)
    with ThreadPoolExecutor(2) as pool:
        rows = [row for rs in pool.map(lambda g: run_rig(g, refs, args.plays), rigs) for row in rs]
    print(f"robust correction on {len(rigs)} mismatched rigs x {len(refs)} references, "
          f"{args.duration:g} s, {args.plays} rig plays each (rig 0 = the model-corrected drive)")
    print(f"{'rig':6} {'reference':15} {'level':>5} {'uncorr.':>9} | " + " ".join(
        f"{'rig ' + str(k):>8}" for k in range(args.plays)))
    for row in rows:
        print(f"{row['rig'].name:6} {row['key']:15} {row['level']:5.2f} {row['unc']:9.3f} | "
              + " ".join(f"{f:8.3f}" for f in row["fits"]))
    worse = min(row["fits"][0] - row["unc"] for row in rows)
    lin = [row for row in rows if not row["rig"].hydraulic and not row["rig"].drifts
           and row["unc"] < 97.0]
    lin97 = min((row["fits"][0] for row in lin), default=float("nan"))
    by2 = [max(row["fits"][:3]) for row in rows]
    by3 = [max(row["fits"][:4]) for row in rows]
    steady = [row for row in rows if not row["rig"].drifts]
    drop = max(float(np.max(-np.diff(row["fits"]))) for row in steady)
    gaps = [(f - rp, row["rig"].name, row["key"], k + 1) for row in rows if row["rig"].drifts
            for k, (f, rp) in enumerate(zip(row["fits"][1:], row["replays"], strict=True))]
    drift_gap, *where_gap = min(gaps, default=(0.0, "-", "-", 0))
    worst3 = min(rows, key=lambda row: max(row["fits"][:4]))
    print()
    print(f"rig 0 minus uncorrected, worst case:           {worse:+.3f} points (goal >= -0.5)")
    print(f"rig 0 where uncorrected < 97 %, linear steady: {lin97:.3f} % over {len(lin)} "
          "cases (goal >= 97)")
    for name, sel in (("linear", False), ("hydraulic", True)):
        part = [row for row in rows if row["rig"].hydraulic is sel]
        if not part:
            continue
        print(f"  {name:9} rigs: rig 0 - unc. worst "
              f"{min(r['fits'][0] - r['unc'] for r in part):+.3f}, median by rig 2 "
              f"{statistics.median(max(r['fits'][:3]) for r in part):.3f}, worst by rig 3 "
              f"{min(max(r['fits'][:4]) for r in part):.3f}")
    print(f"median by rig 2:                               {statistics.median(by2):.3f} % "
          "(goal >= 99.9)")
    print(f"worst case by rig 3:                           {min(by3):.3f} % (goal >= 99.5; "
          f"{worst3['rig'].name} {worst3['key']})")
    print("cases below 99.5 % by rig 3: " + ", ".join(
        f"{row['rig'].name} {row['key']} {max(row['fits'][:4]):.3f}"
        for row in rows if max(row["fits"][:4]) < 99.5))
    print(f"largest drop between plays, rigs without drift: {drop:.3f} points (goal <= 0.1)")
    print(f"drifting rigs, new drive minus previous replayed: {drift_gap:+.3f} points "
          f"(goal >= -0.1; {where_gap[0]} {where_gap[1]}, rig {where_gap[2]})")
    print(f"{time.monotonic() - t0:.0f} s")
    for g in rigs:
        print(f"{g.name}: {g.describe()}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
