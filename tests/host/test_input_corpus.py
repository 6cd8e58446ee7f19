"""One corpus of drive files, one verdict per file, for every reader of a drive.

tests/data/inputs/manifest.json says for each case whether a reader must
accept it (the drive is played: one response sample per drive sample) or
refuse it (one line naming the problem, exit status 2), and why. ilcrig's
reader (as ``ilcrig play`` reads a drive: ``io.read_signal(path,
rate_hz=1000, unit="mm")`` and the default limits, ilcrig.limits.DEFAULT_LIMITS,
which are the linear rig's) and rigsim (``build/rigsim --plant
hil/plants/linear.ini < case``, the linear rig, the default before issue 13) are held to the same
verdicts.

Where rigsim disagrees with a verdict, add the case to RIGSIM_DISAGREES
(an ``xfail(strict=True)`` whose reason says what rigsim does); today the
list is empty: rigsim's reader (firmware/ports/linux/rig_drive_csv.c) and
ilcrig's agree on every case.
"""

from __future__ import annotations

import json
import subprocess
from pathlib import Path

import numpy as np
import pytest

from conftest import DEFAULT_PLANT, require_rigsim
from ilcrig import io
from ilcrig.errors import DataFileError, LimitError
from ilcrig.limits import DEFAULT_LIMITS

CORPUS = Path(__file__).resolve().parents[1] / "data" / "inputs"
MANIFEST = json.loads((CORPUS / "manifest.json").read_text(encoding="utf-8"))
CASES = {c["file"]: c for c in MANIFEST["cases"]}
RATE = MANIFEST["rate_hz"]

#: Cases today's rigsim gets wrong, and what it does.
RIGSIM_DISAGREES: dict[str, str] = {}


def _host(path: Path) -> tuple[bool, str, np.ndarray | None]:
    try:
        ch = io.read_signal(path, rate_hz=RATE, unit="mm")
        DEFAULT_LIMITS.check(ch.samples, RATE)
    except (DataFileError, LimitError) as exc:
        return False, str(exc), None
    return True, "", ch.samples


def test_the_manifest_names_every_file_and_every_file_is_in_it():
    files = {p.name for p in CORPUS.iterdir() if p.suffix == ".csv"}
    assert files == set(CASES)
    assert set(RIGSIM_DISAGREES) <= set(CASES)
    for c in CASES.values():
        assert c["expect"] in ("accept", "refuse") and c["why"]
        assert (c["expect"] == "accept") == ("samples" in c)


@pytest.mark.parametrize("name", sorted(CASES))
def test_ilcrig_reader(name):
    case = CASES[name]
    ok, msg, x = _host(CORPUS / name)
    if case["expect"] == "accept":
        assert ok, f"{name}: refused ({msg}); the manifest says accept: {case['why']}"
        assert x.size == case["samples"]
    else:
        assert not ok, f"{name}: accepted; the manifest says refuse: {case['why']}"
        assert "\n" not in msg
        assert name in msg or "limit" in msg


def test_converted_lengths_are_in_mm():
    mm = io.read_signal(CORPUS / "plain.csv", unit="mm").samples
    for name, unit in (("inches.csv", "in"), ("metres.csv", "m")):
        ch = io.read_signal(CORPUS / name, unit="mm")
        assert ch.unit == "mm" and ch.from_unit == unit
        assert ch.conversion.startswith(f"converted drive_{unit} to mm")
        np.testing.assert_allclose(ch.samples, mm, atol=2e-5)  # 6 decimals of an inch


def _rigsim_case(name):
    reason = RIGSIM_DISAGREES.get(name)
    marks = [pytest.mark.xfail(strict=True, reason=reason)] if reason else []
    return pytest.param(name, marks=marks, id=name)


@pytest.mark.parametrize("name", [_rigsim_case(n) for n in sorted(CASES)])
def test_rigsim_agrees(name):
    rigsim = require_rigsim()
    case = CASES[name]
    p = subprocess.run(
        [str(rigsim), "--plant", str(DEFAULT_PLANT)],
        stdin=(CORPUS / name).open("rb"),
        capture_output=True,
        timeout=30,
    )
    err = p.stderr.decode(errors="replace").strip()
    if case["expect"] == "accept":
        assert p.returncode == 0, f"{name}: rigsim refused ({err}); {case['why']}"
        rows = p.stdout.decode().strip().splitlines()
        assert rows[0].startswith("time_s,") and len(rows) - 1 == case["samples"]
    else:
        assert p.returncode == 2, f"{name}: rigsim exit {p.returncode}; {case['why']}"
        assert p.stdout == b"" and len(err.splitlines()) == 1


def test_rigsim_refuses_a_drive_over_the_velocity_limit():
    rigsim = require_rigsim()
    x = np.zeros(200)
    x[100:] = 9.2  # one step of 9.2 mm in a 1 ms tick: 9200 mm/s > 9000 mm/s
    t = np.arange(x.size) / RATE
    csv = "time_s,drive_mm\n" + "".join(f"{a:.6f},{b:.6f}\n" for a, b in zip(t, x))
    p = subprocess.run([str(rigsim), "--plant", str(DEFAULT_PLANT)], input=csv,
                       capture_output=True, text=True, timeout=30)
    assert p.returncode == 2 and p.stdout == ""
    assert "velocity" in p.stderr and len(p.stderr.strip().splitlines()) == 1


def test_rigsim_help_states_its_input_format():
    rigsim = require_rigsim()
    p = subprocess.run([str(rigsim), "--help"], capture_output=True, text=True, timeout=30)
    assert p.returncode == 0
    assert "time_s,<name>_mm" in p.stdout
