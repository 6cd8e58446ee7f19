"""Calibration of the linear virtual rig (the paper's model; the default rig
until issue 13, whose calibrated hydraulic rig tests/host/test_calibration_paper.py
checks).

With the drive equal to the reference (no correction), build/rigsim on
hil/plants/linear.ini must give fits within +-10 points of the paper's
initial values on ilcrig.signals.reference_set(); linear-damper.ini is checked
on pink noise. See docs/calibration.md.
"""
from __future__ import annotations

import io
import subprocess
from pathlib import Path

import numpy as np
import pytest

from ilcrig import paper
from ilcrig.metrics import fit
from ilcrig.signals import reference_set

ROOT = Path(__file__).resolve().parents[2]
RIGSIM = ROOT / "build" / "rigsim"
PLANTS = ROOT / "hil" / "plants"
RATE_HZ = 1000

# The paper's uncorrected (initial) fits, %: the one table in ilcrig.paper.
PAPER = {k: paper.FITS[(k, "model", 0)] for k in ("multisine", "pink", "road")}


def rigsim_response(plant: Path, drive: np.ndarray, rate_hz: int = RATE_HZ) -> np.ndarray:
    if not RIGSIM.is_file():
        pytest.fail(f"{RIGSIM} is missing: run `make build` first")
    t = np.arange(drive.size) / rate_hz
    text = "time_s,drive_mm\n" + "".join(f"{a:.6f},{b:.9f}\n" for a, b in zip(t, drive))
    p = subprocess.run([str(RIGSIM), "--plant", str(plant)], input=text,
                       capture_output=True, text=True, check=False)
    assert p.returncode == 0, p.stderr
    data = np.loadtxt(io.StringIO(p.stdout), delimiter=",", skiprows=1)
    assert data.shape == (drive.size, 2)
    return data[:, 1]


@pytest.fixture(scope="module")
def refs() -> dict[str, np.ndarray]:
    return reference_set(rate_hz=RATE_HZ, duration_s=20, seed=0)


@pytest.mark.parametrize("name", ["multisine", "pink", "road"])
def test_linear_rig_uncorrected_fit_near_paper(refs, name):
    r = refs[name]
    x = rigsim_response(PLANTS / "linear.ini", r)
    f = fit(x, r)
    print(f"linear.ini {name}: rms {np.sqrt(np.mean(r ** 2)):.2f} mm, "
          f"uncorrected fit {f:.2f} % (paper {PAPER[name]:.2f} %)")
    assert abs(f - PAPER[name]) <= 10.0


def test_linear_damper_rig_pink_close_to_linear(refs):
    r = refs["pink"]
    f_damper = fit(rigsim_response(PLANTS / "linear-damper.ini", r), r)
    f_default = fit(rigsim_response(PLANTS / "linear.ini", r), r)
    print(f"linear-damper.ini pink: uncorrected fit {f_damper:.2f} % (linear {f_default:.2f} %)")
    assert abs(f_damper - PAPER["pink"]) <= 10.0
    # the specimen's influence is small, as the paper measured (88.21 vs 87.87 %)
    assert f_damper < f_default
    assert f_default - f_damper < 2.0
