"""Scan MTS 850-class hydraulic plant parameters against the paper's rig figures.

For each candidate plant (build/rigsim's hydraulic actuator, docs/plant-physics.md)
it prints the uncorrected fits of the multisine / pink / road references, the
fits after the paper's one model-based correction (tests/host/paperproc.py, the
frozen procedure: each plant identifies its own model from the multisine played
on it), the same plant with the damper specimen on pink, and the peak load
pressure and spool of the corrected plays (rigsim --capacity, played). It
prints figures, never pass/fail; docs/calibration.md discusses the scan.

The references are ilcrig.signals.reference_set(rate_hz=1000, duration_s=20,
seed=0) at paperproc.RMS_MM (an 850-class rig's capacity,
docs/plant-physics.md#capacity); a candidate's ``level.<case>`` scales them.

Usage: .venv/bin/python bench/calibration_scan.py [--only LABEL ...]
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests" / "host"))
import paperproc
import rigfamily as rf
from ilcrig import paper

CASES = ("multisine", "pink", "road")

#: The scan's centre ("C"): mts850.ini's 850-class rig with a 50/36 mm actuator,
#: a stiffer position loop, a better-damped valve and shorter hoses (the first
#: rows of SCAN are the path from mts850.ini to it).
BASE: dict[str, float] = {
    "rate_hz": 1000, "controller.kp": 0.008, "controller.ki": 0, "controller.kd": 0,
    "controller.kff": 0.57,
    "valve.natural_frequency_hz": 97, "valve.damping": 0.5, "valve.spool_limit": 1.2,
    "valve.rated_flow_l_min": 63, "valve.rated_drop_bar": 70, "valve.lap": 0,
    "valve.laminar_bar": 1,
    "hydraulics.supply_bar": 207, "hydraulics.return_bar": 3,
    "hydraulics.bulk_modulus_mpa": 1400,
    "actuator.bore_mm": 50, "actuator.rod_mm": 36, "actuator.area_ratio": 1,
    "actuator.stroke_mm": 250, "actuator.max_velocity_mm_s": 0,
    "actuator.moving_mass_kg": 12, "actuator.hose_volume_cm3": 15,
    "actuator.leakage_l_min_bar": 0.002,
    "friction.coulomb_n": 50, "friction.breakaway_n": 80, "friction.stribeck_mm_s": 10,
    "friction.viscous_n_s_m": 100, "friction.smoothing_mm_s": 2,
    "sensor.bits": 16, "sensor.noise_um_rms": 1,
}

#: The damper specimen (damper.ini's, mts850-damper.ini's) and its body's mass.
DAMPER = dict(rf.DAMPER)
DAMPER_MASS_KG = 3.0

_MTS850_LOOP = {"controller.kp": 0.0028, "valve.damping": 0.3, "actuator.hose_volume_cm3": 25}
_CHOSEN = {"actuator.moving_mass_kg": 10, "valve.lap": -0.03, "sensor.noise_um_rms": 2,
           "controller.kff": 0.55}

#: The candidates: label -> keys changed from BASE; ``level.<case>`` changes a
#: reference's level (a factor on paperproc.RMS_MM) instead. hil/plants/default.ini
#: is "chosen".
SCAN: dict[str, dict[str, float]] = {
    # the path from mts850.ini: the uncorrected row
    "mts850.ini": {**_MTS850_LOOP, "actuator.bore_mm": 40, "actuator.rod_mm": 32},
    "bore 50/36": _MTS850_LOOP,
    "bore 50/36 kp .006": {**_MTS850_LOOP, "controller.kp": 0.006},
    "bore 50/36 kp .008 hose 15": {**_MTS850_LOOP, "controller.kp": 0.008,
                                   "actuator.hose_volume_cm3": 15},
    "C": {},
    # one effect at a time from C: the corrected row
    "C noise 3 um": {"sensor.noise_um_rms": 3},
    "C noise 10 um": {"sensor.noise_um_rms": 10},
    "C leakage 0.02": {"actuator.leakage_l_min_bar": 0.02},
    "C viscous 1000": {"friction.viscous_n_s_m": 1000},
    "C coulomb 200/320": {"friction.coulomb_n": 200, "friction.breakaway_n": 320},
    "C bulk 1100 MPa": {"hydraulics.bulk_modulus_mpa": 1100},
    "C supply 140 bar": {"hydraulics.supply_bar": 140},
    "C levels 1.5 x": {"level.multisine": 1.5, "level.pink": 1.5, "level.road": 1.5},
    "C overlap 0.02": {"valve.lap": 0.02},
    "C overlap 0.05": {"valve.lap": 0.05},
    "C underlap 0.02": {"valve.lap": -0.02},
    "C underlap 0.03 noise 2": {"valve.lap": -0.03, "sensor.noise_um_rms": 2},
    "C underlap 0.05": {"valve.lap": -0.05},
    # around the chosen set
    "C m10 underlap .03 n2": {**_CHOSEN, "controller.kff": 0.57},
    "chosen (default.ini)": _CHOSEN,
    "chosen kff .53": {**_CHOSEN, "controller.kff": 0.53},
    "chosen kp .009": {**_CHOSEN, "controller.kp": 0.009},
}


def plant_text(keys: dict[str, float]) -> str:
    return "".join(f"{k} = {v:.9g}\n" for k, v in keys.items())


def evaluate(keys: dict[str, float], refs: dict[str, np.ndarray], tmp: Path,
             cases=CASES) -> dict[str, tuple[float, float, float, float]]:
    """case -> (uncorrected fit, corrected fit, peak pressure, peak spool) of the
    corrected play."""
    text = plant_text(keys)

    def plant(drive: np.ndarray) -> np.ndarray:
        return rf.play(drive, text, tmp)

    model = paperproc.identify(refs["multisine"], plant)
    out = {}
    for c in cases:
        unc, cor, u = paperproc.fits(refs[c], model, plant)
        out[c] = (unc, cor, *paperproc.played_peaks(text, u, tmp))
    return out


def row(label: str, over: dict[str, float]) -> str:
    keys = {**BASE, **{k: v for k, v in over.items() if not k.startswith("level.")}}
    refs = paperproc.references({c: over.get(f"level.{c}", 1.0) for c in CASES})
    with tempfile.TemporaryDirectory(prefix="calscan-") as d:
        tmp = Path(d)
        dk = {**keys, **DAMPER,
              "actuator.moving_mass_kg": keys["actuator.moving_mass_kg"] + DAMPER_MASS_KG}
        try:
            a = evaluate(keys, refs, tmp)
            b = evaluate(dk, refs, tmp, cases=("pink",))
        except (RuntimeError, subprocess.CalledProcessError) as e:
            return f"{label:26} | refused: {str(e).splitlines()[-1][-90:]}"
    unc = " ".join(f"{a[c][0]:6.2f}" for c in CASES)
    cor = " ".join(f"{a[c][1]:6.2f}" for c in CASES)
    p = max(v[2] for v in (*a.values(), *b.values()))
    s = max(v[3] for v in (*a.values(), *b.values()))
    return f"{label:26} | {unc} | {cor} | {b['pink'][1]:6.2f} | {p:5.2f} {s:5.2f}"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--only", nargs="*", help="labels to run (default all)")
    args = ap.parse_args()
    todo = [(k, v) for k, v in SCAN.items() if not args.only or k in args.only]
    tgt_u = " ".join(f"{paper.FITS[(c, 'model', 0)]:6.2f}" for c in CASES)
    tgt_c = " ".join(f"{paper.FITS[(c, 'rig', 0)]:6.2f}" for c in CASES)
    print(f"{'plant':26} | uncorrected ms/pink/road | paper-corrected ms/pink/road "
          f"| damper pink | p_L  spool")
    print(f"{'(paper)':26} | {tgt_u} | {tgt_c} | {paper.FITS[('pink, damper', 'rig', 0)]:6.2f} |")
    with ThreadPoolExecutor(2) as pool:
        for line in pool.map(lambda kv: row(kv[0], kv[1]), todo):
            print(line, flush=True)
    print("references: " + ", ".join(f"{c} {paperproc.RMS_MM[c]:g} mm rms" for c in CASES)
          + "; p_L, spool: the largest over the corrected plays (damper included), "
            "fractions of supply - return and of the spool limit")


if __name__ == "__main__":
    main()
