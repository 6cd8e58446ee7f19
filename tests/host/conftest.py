"""Shared fixtures of the host tests: the virtual rig, build/rigsim.

A missing build/rigsim fails the tests that need it (``make test`` builds it
first); there is no fallback plant.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).parent))

ROOT = Path(__file__).resolve().parents[2]
RIGSIM = ROOT / "build" / "rigsim"
DEFAULT_PLANT = ROOT / "hil" / "plants" / "linear.ini"


def require_rigsim() -> Path:
    """build/rigsim, or fail the test (never skip, never fall back)."""
    if not (RIGSIM.is_file() and os.access(RIGSIM, os.X_OK)):
        pytest.fail(f"{RIGSIM} is missing: build it with `make` (make test does)", pytrace=False)
    return RIGSIM


def rigsim(drive: np.ndarray, rate_hz: float = 1000.0) -> np.ndarray:
    """Play `drive` (mm) through build/rigsim with the linear plant (hil/plants/linear.ini)."""
    require_rigsim()
    t = np.arange(drive.size) / rate_hz
    csv = "time_s,drive_mm\n" + "\n".join(f"{a:.6f},{b:.12g}" for a, b in zip(t, drive))
    out = subprocess.run([str(RIGSIM), "--plant", str(DEFAULT_PLANT)], input=csv,
                         capture_output=True, text=True, check=True, timeout=60).stdout
    lines = out.strip().splitlines()
    assert lines[0].startswith("time_s,"), lines[0]
    return np.array([float(line.split(",")[1]) for line in lines[1:]])


@pytest.fixture(scope="session")
def virtual_rig():
    """(callable, name): build/rigsim on the linear plant."""
    require_rigsim()
    return rigsim, "build/rigsim --plant hil/plants/linear.ini"


@pytest.fixture
def fake_target():
    """``start(channel, **kw)``: a started fake_target.FakeTarget, closed after the test."""
    from fake_target import FakeTarget  # python-can and cantools: only the tests that use it

    made = []

    def start(channel: str, **kw):
        tgt = FakeTarget(channel, **kw)
        tgt.start()
        made.append(tgt)
        return tgt

    yield start
    for tgt in made:
        tgt.close()
