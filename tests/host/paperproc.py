"""The paper's one model-based correction, frozen (issue 13).

Written out here, independent of ilcrig's defaults (workflow.fit_model, the
robust correction), so that the calibration of the virtual rig does not move
when those evolve. tests/host/test_calibration_paper.py asserts the
calibration with it; bench/calibration_scan.py scans plant parameters with it.

The procedure, every parameter in this file:

1. identify an ARX model from the multisine reference played on the rig
   (each plant identifies its own model): ``arx.identify(u, y, rate_hz=1000,
   nk=range(0, 11), max_na=10, max_nb=10)``;
2. 3 model iterations of u <- u + L e, e = r - model(u), u starting at r,
   with L the stable inverse (``ilcrig.inverse.StableInverse``) regularised
   at lambda = 1e-4 of the peak of |P|, learning gain gamma = 1, no Q filter;
3. play the result once on the rig (the paper's "corrected" fit).
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import numpy as np
import rigfamily as rf
from ilcrig import arx, metrics, signals
from ilcrig.arx import ArxModel
from ilcrig.inverse import StableInverse

RATE_HZ = 1000
NK = range(0, 11)
MAX_NA = 10
MAX_NB = 10
REL_REG = 1e-4  # lambda, relative to the peak of |P|
GAMMA = 1.0
MODEL_ITERATIONS = 3

#: The rms the calibration plays ilcrig.signals.reference_set(rate_hz=1000,
#: duration_s=20, seed=0) at, mm, frozen here: an 850-class rig's capacity
#: (docs/plant-physics.md#capacity; the paper gives none). The standard set
#: was 3 / 5 / 8 mm rms, beyond such a rig, and is now these
#: (ilcrig.signals.STANDARD_RMS_MM).
RMS_MM = {"multisine": 1.0, "pink": 1.5, "road": 8.0}
DURATION_S = 20.0
SEED = 0

Plant = Callable[[np.ndarray], np.ndarray]


def references(levels: dict[str, float] | None = None) -> dict[str, np.ndarray]:
    """The calibration's references (mm): the standard set's signals at
    :data:`RMS_MM` times `levels` (a case's factor, default 1)."""
    std = signals.reference_set(rate_hz=RATE_HZ, duration_s=DURATION_S, seed=SEED)
    lv = levels or {}
    return {k: signals.scale(std[k], rms_mm=RMS_MM[k] * lv.get(k, 1.0)) for k in RMS_MM}


def identify(multisine: np.ndarray, plant: Plant) -> ArxModel:
    """Step 1: the model from the multisine reference played on `plant`."""
    y = plant(multisine)
    return arx.identify(multisine, y, rate_hz=RATE_HZ, nk=NK, max_na=MAX_NA, max_nb=MAX_NB)


def corrected_drive(r: np.ndarray, model: ArxModel) -> np.ndarray:
    """Step 2: the drive after the model iterations (mm)."""
    inv = StableInverse(model, rel_reg=REL_REG)
    u = np.array(r, dtype=np.float64)
    for _ in range(MODEL_ITERATIONS):
        u = u + GAMMA * inv.apply(r - model.simulate(u))  # no Q filter
    return u


def fits(r: np.ndarray, model: ArxModel, plant: Plant) -> tuple[float, float, np.ndarray]:
    """Uncorrected fit, the paper's corrected fit (step 3), %, and the corrected drive."""
    u = corrected_drive(r, model)
    return metrics.fit(plant(r), r), metrics.fit(plant(u), r), u



def played_peaks(plant_text: str, drive: np.ndarray, tmp: Path) -> tuple[float, float]:
    """Peak load pressure / (supply - return) and peak spool / its limit of
    `drive` played through the loop (``rigsim --capacity``, played)."""
    cap = rf.capacity(plant_text, drive, tmp)
    return cap["played_pressure"], cap["played_spool"]
