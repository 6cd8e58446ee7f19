"""``ilcrig iterate``: the file-based rig loop against a simulated external controller.

The controller is played by the test: it reads each drive file with an independent
RPC III reader (tests/host/rpc_oracle.py), plays it through build/rigsim, and writes
the response as an RPC III .rsp with an independent writer, at the rig's rate (and
once at 1024 Hz against a 1000 Hz drive).
"""

from __future__ import annotations

import hashlib
import io as _io
import json
import re
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest
import rpc_oracle
from scipy import signal as sps

from conftest import require_rigsim
from ilcrig import cli, io, signals, workflow

ROOT = Path(__file__).resolve().parents[2]
RATE = 1000.0
DEFAULT = ROOT / "hil" / "plants" / "linear.ini"
DAMPER = ROOT / "hil" / "plants" / "linear-damper.ini"


def _rigsim(drive: np.ndarray, plant: Path) -> np.ndarray:
    t = np.arange(drive.size) / RATE
    csv = "time_s,drive_mm\n" + "\n".join(f"{a:.6f},{b:.9g}" for a, b in zip(t, drive))
    out = subprocess.run([str(require_rigsim()), "--plant", str(plant)], input=csv,
                         capture_output=True, text=True, check=True).stdout
    return np.loadtxt(_io.StringIO(out), delimiter=",", skiprows=1)[:, 1]


def controller(drive_file: Path, response_file: Path, plant: Path = DEFAULT,
               rate_hz: float = RATE, shift: int = 0, n_extra: int = 0) -> None:
    """Play a drive file as an external controller would."""
    h, (drive,) = rpc_oracle.read(drive_file)
    assert h["TIME_TYPE"] == "DRIVE"
    n = int(h.get("ILCRIG_NUM_POINTS", drive.size))
    y = _rigsim(drive[:n], plant)
    if shift:
        y = np.r_[np.zeros(shift), y[:-shift]]
    if rate_hz != RATE:
        y = sps.resample_poly(y, 128, 125)
    if n_extra:
        y = np.r_[y, np.zeros(n_extra)]
    rpc_oracle.write(response_file, y, rate_hz)


@pytest.fixture(scope="module")
def model(tmp_path_factory):
    d = tmp_path_factory.mktemp("ident")
    u, _ = workflow.identification_stimulus(RATE, 20.0)
    io.write_signal(d / "u.csv", u, RATE)
    io.write_signal(d / "y.csv", _rigsim(u, DEFAULT), RATE)
    assert cli.main(["identify", "--drive", str(d / "u.csv"), "--response", str(d / "y.csv"),
                     "-o", str(d / "m.json")]) == 0
    return d / "m.json"


def _snapshot(d: Path) -> dict[str, str]:
    return {p.name: hashlib.sha256(p.read_bytes()).hexdigest() for p in sorted(d.iterdir())}


def _run(tmp_path, model, key="pink", plant=DEFAULT, extra=(), rate_hz=RATE, ref=None):
    ref = signals.reference_set(duration_s=10.0)[key] if ref is None else ref
    rf = tmp_path / f"{key}.rsp"
    io.write_signal(rf, ref, RATE)
    run = tmp_path / f"run-{key}"
    assert cli.main(["iterate", str(rf), "--model", str(model), "--dir", str(run), *extra]) == 0
    return ref, run


@pytest.mark.parametrize("key", ["multisine", "pink", "road"])
def test_the_loop_reaches_99_5_by_rig_3_and_stops(tmp_path, model, capsys, key):
    ref, run = _run(tmp_path, model, key)
    for k in range(7):
        state = json.loads((run / "run.json").read_text())
        if state["done"]:
            break
        drive = run / state["drives"][k]["file"]
        assert drive.suffix == ".drv"
        rate = 1024.0 if k == 0 and key == "pink" else RATE  # once at the controller's rate
        controller(drive, tmp_path / f"resp-{k}.rsp", rate_hz=rate)
        assert cli.main(["iterate", "--dir", str(run), "--response",
                         str(tmp_path / f"resp-{k}.rsp")]) == 0
    out = capsys.readouterr().out
    state = json.loads((run / "run.json").read_text())
    fits = [p["fit"] for p in state["plays"]]
    print(f"iterate {key}: rig fits " + " ".join(f"{f:.3f}" for f in fits)
          + f"; {state['stop_reason']}")
    assert state["done"] and state["stop_reason"] == "every criterion holds", (fits, out)
    assert max(fits[:4]) >= 99.5
    assert f"use {state['drives'][state['best']]['file']}" in out
    if key == "pink":
        assert "resampled 1024 Hz -> 1000 Hz (125/128" in out
    summary = json.loads((run / "summary.json").read_text())
    assert [it["fit"] for it in summary["iterations"]] == fits
    assert {"fit", "predicted_fit", "level", "criteria"} <= set(summary["iterations"][0])
    # the drives as a controller reads them are ilcrig's samples
    for d in state["drives"]:
        _, (x,) = rpc_oracle.read(run / d["file"])
        np.testing.assert_array_equal(x[: ref.size], io.read_signal(run / d["file"]).samples)


def test_a_harder_rig_iterates_learns_and_resumes_bit_identically(tmp_path, model, capsys):
    """The damper rig: more than one play; a copy of the run directory taken
    between plays (a crash, another machine) gives the same next drive."""
    ref, run = _run(tmp_path, model, "pink", extra=["--target-fit", "100", "--max-plays", "4"])
    twin = None
    for k in range(4):
        state = json.loads((run / "run.json").read_text())
        if state["done"]:
            break
        controller(run / state["drives"][k]["file"], tmp_path / f"r{k}.rsp", plant=DAMPER)
        if k == 1:
            twin = tmp_path / "twin"
            shutil.copytree(run, twin)
            assert cli.main(["iterate", "--dir", str(twin), "--response",
                             str(tmp_path / "r1.rsp")]) == 0
        assert cli.main(["iterate", "--dir", str(run), "--response",
                         str(tmp_path / f"r{k}.rsp")]) == 0
    state = json.loads((run / "run.json").read_text())
    assert len(state["plays"]) >= 2
    assert twin is not None
    a = io.read_signal(run / "drive-2.drv").samples
    b = io.read_signal(twin / "drive-2.drv").samples
    np.testing.assert_array_equal(a, b)
    # drive-0's scale kept, count for count comparable
    h0, _ = rpc_oracle.read(run / "drive-0.drv")
    h2, _ = rpc_oracle.read(run / "drive-2.drv")
    assert h0["SCALE.CHAN_1"] == h2["SCALE.CHAN_1"]
    assert cli.main(["iterate", "--dir", str(run), "--status"]) == 0
    assert "play | predicted %" in capsys.readouterr().out


def test_a_window_changes_the_drive_only_inside_it(tmp_path, model):
    ref, run = _run(tmp_path, model, "road", plant=DAMPER,
                    extra=["--window", "4:6", "--target-fit", "99.999", "--format", "drv"])
    controller(run / "drive-0.drv", tmp_path / "r0.rsp", plant=DAMPER)
    assert cli.main(["iterate", "--dir", str(run), "--response", str(tmp_path / "r0.rsp")]) == 0
    _, (d0,) = rpc_oracle.read(run / "drive-0.drv")
    h1, (d1,) = rpc_oracle.read(run / "drive-1.drv")
    scale = float(h1["SCALE.CHAN_1"])
    c0, c1 = np.round(d0 / scale), np.round(d1 / scale)
    t = np.arange(c0.size) / RATE
    outside = (t < 4.0) | (t > 6.0)
    assert np.array_equal(c0[outside], c1[outside])  # count for count
    assert not np.array_equal(c0[~outside], c1[~outside])


def _bad(tmp_path, model, make, match, extra=()):
    ref, run = _run(tmp_path, model, "pink")
    before = _snapshot(run)
    resp = tmp_path / "bad.rsp"
    make(run, resp)
    rc = cli.main(["iterate", "--dir", str(run), "--response", str(resp), *extra])
    assert rc == 2
    assert _snapshot(run) == before
    return rc


@pytest.mark.parametrize("case, match", [
    ("length", r"has 10500 samples .* has 10000"),
    ("rate", r"sampled at 1001.7 Hz, the drive at 1000 Hz: no ratio"),
    ("channel", r"not a length|unit"),
    ("truncated", r"bad\.rsp"),
    ("nan", r"not finite"),
    ("delay", r"delay against drive-0\.drv is \d+ samples, the model's \d+"),
])
def test_a_response_that_does_not_fit_is_refused_and_the_run_unchanged(
        tmp_path, model, capsys, case, match):
    def make(run, resp):
        drive = run / "drive-0.drv"
        if case == "length":
            controller(drive, resp, n_extra=500)
        elif case == "rate":
            rpc_oracle.write(resp, np.sin(np.arange(10017) / 20.0), 1001.7)
        elif case == "channel":
            rpc_oracle.write(resp, np.sin(np.arange(10000) / 20.0), RATE, "force", "N")
        elif case == "truncated":
            controller(drive, resp)
            resp.write_bytes(resp.read_bytes()[:-4000])
        elif case == "delay":
            controller(drive, resp, shift=20)
    if case == "nan":
        ref, run = _run(tmp_path, model, "pink")
        before = _snapshot(run)
        controller(run / "drive-0.drv", tmp_path / "ok.rsp")
        x = io.read_signal(tmp_path / "ok.rsp").samples.copy()
        x[1234] = np.nan
        np.savez(tmp_path / "bad.npz", displacement_mm=x, rate_hz=RATE)
        rc = cli.main(["iterate", "--dir", str(run), "--response", str(tmp_path / "bad.npz")])
        assert rc == 2 and _snapshot(run) == before
    else:
        _bad(tmp_path, model, make, match)
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and re.search(match, err[0]), err


def test_a_changed_delay_is_taken_when_accepted(tmp_path, model, capsys):
    ref, run = _run(tmp_path, model, "pink")
    controller(run / "drive-0.drv", tmp_path / "r.rsp", shift=20)
    assert cli.main(["iterate", "--dir", str(run), "--response", str(tmp_path / "r.rsp"),
                     "--accept-delay-change"]) == 0
    assert "Taken as it is (--accept-delay-change)" in capsys.readouterr().out


def test_a_window_outside_the_record_and_another_reference_are_refused(tmp_path, model, capsys):
    ref = signals.reference_set(duration_s=10.0)["pink"]
    io.write_signal(tmp_path / "r.csv", ref, RATE)
    run = tmp_path / "run"
    assert cli.main(["iterate", str(tmp_path / "r.csv"), "--model", str(model), "--dir",
                     str(run), "--window", "8:12"]) == 2
    assert not run.exists()
    assert "not inside the record" in capsys.readouterr().err
    assert cli.main(["iterate", str(tmp_path / "r.csv"), "--model", str(model), "--dir",
                     str(run)]) == 0
    assert (run / "drive-0.csv").is_file()  # the format follows the reference's
    before = _snapshot(run)
    io.write_signal(tmp_path / "r2.csv", 0.5 * ref, RATE)
    assert cli.main(["iterate", str(tmp_path / "r2.csv"), "--model", str(model), "--dir",
                     str(run)]) == 2
    assert "a run of another reference or model" in capsys.readouterr().err
    assert _snapshot(run) == before
