"""Acceptance on the virtual rig over vcan: `ilcrig identify` then `ilcrig correct`.

Runs the CLI in-process (``ilcrig.cli.main(argv)``) against ``build/rigtarget
--free-run`` started here: the default rig (hil/plants/default.ini, the
hydraulic rig calibrated to the paper's real-rig results; node 1) for the
three reference signals and the same rig with the specimen damper (damper.ini,
node 2) for pink noise. ilcrig beats the paper on each, with its own default
settings: the first rig play (rig 0) is at least the paper's one correction on
its real rig (93.07 / 88.21 / 96.41 / 87.87 %), and by rig 3 (the best of rig 0
.. rig 3, the drive ilcrig delivers) the rig fit is at least 99.5 %. (tests/host/test_calibration_paper.py holds rig 0 against the
paper's procedure run on this rig, 20 s references, through build/rigsim.)
10 s references and a 10 s identification multisine (`identify --duration 10`;
the CLI's default is 20 s) keep it quick inside the VM; the table, the paper's
figures beside ours, goes to the test log. Every bus option is the default a user gets (the heartbeat timeout
is the target's own 100 ms): with the heartbeat sent by python-can's thread,
the default-options pink play faulted with HEARTBEAT at sample 7474 in the VM.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from ilcrig import cli, io, metrics, paper, session, signals, targets

ROOT = Path(__file__).resolve().parents[2]
PLANTS = ROOT / "hil" / "plants"
DURATION_S = 10.0
BUS = ["--interface", "socketcan", "--channel", "vcan0"]
CASES = [("default", "multisine"), ("default", "pink"), ("default", "road"), ("damper", "pink")]
NODES = {"default": 1, "damper": 2}
ROWS: list[str] = []


def _fits(figs, paper_figs) -> str:
    return " ".join(f"{f:7.2f}" + (f" ({p:5.2f})" if p is not None else " " * 8)
                    for f, p in zip(figs, paper_figs, strict=True))


@pytest.fixture(scope="module")
def rigs(vcan):
    procs = [targets.TargetProcess(vcan[0], node=NODES[c], plant=PLANTS / f"{c}.ini")
             for c in NODES]
    yield procs
    for p in procs:
        p.stop()


@pytest.fixture(scope="module")
def models(rigs, tmp_path_factory):
    out = {}
    d = tmp_path_factory.mktemp("models")
    for c, node in NODES.items():
        path = d / f"{c}.json"
        rc = cli.main(["identify", *BUS, "--node", str(node), "--duration", str(DURATION_S),
                       "-o", str(path)])
        assert rc == 0 and path.is_file(), f"identify on the {c} rig failed (exit {rc})"
        out[c] = path
    return out


def test_the_session_heartbeat_is_the_kernels(rigs):
    with session.Rig.open("socketcan", "vcan0", node=1) as rig:
        assert rig.heartbeat_by == "kernel"
        assert rig.read_param("HEARTBEAT_TIMEOUT") == 100  # the plant file's default
        # the frames in flight both ways stay within the kernel's receive backlog
        backlog = int(Path("/proc/sys/net/core/netdev_max_backlog").read_text())
        assert 2 <= rig.window <= backlog - 64


@pytest.mark.parametrize("config, key", CASES)
def test_identify_and_correct_beat_the_paper_and_reach_99_5_percent_on_the_rig(models, tmp_path, config, key):
    ref = signals.reference_set(duration_s=DURATION_S)[key]
    ref_file = tmp_path / f"{key}.csv"
    io.write_signal(ref_file, ref, 1000.0)
    drive, summary = tmp_path / "drive.drv", tmp_path / "summary.json"
    rc = cli.main(["correct", str(ref_file), "--model", str(models[config]), *BUS,
                   "--node", str(NODES[config]), "--iterations", "3", "--target-fit", "99.5",
                   "-o", str(drive), "--summary", str(summary)])
    assert rc == 0
    s = json.loads(summary.read_text())
    rig = [it["fit"] for it in s["iterations"] if it["source"] == "rig"]
    model = [it["fit"] for it in s["iterations"] if it["source"] == "model"]
    case = key + ("" if config == "default" else ", " + config)
    ROWS.append(f"{case:<14} model " + _fits(model, [paper.fit(case, "model", i)
                                                   for i in range(len(model))])
                + " | rig " + _fits(rig, [paper.fit(case, "rig", i) for i in range(len(rig))]))
    print("\nfit % per play, the paper's in brackets\n" + "\n".join(ROWS))
    assert 1 <= len(rig) <= 4
    paper_rig0 = paper.fit(case, "rig", 0)
    assert paper_rig0 is not None and rig[0] >= paper_rig0, (
        f"{case}: rig 0 {rig[0]:.3f} % < the paper's {paper_rig0} %")
    assert max(rig) >= 99.5, f"{key} on the {config} rig: rig fits {rig}"
    assert s["final_fit_rig"] == pytest.approx(max(rig))
    assert drive.is_file() and io.read_signal(drive).samples.size == ref.size


def test_correct_on_a_mismatched_family_rig_meets_the_robust_bounds(vcan, tmp_path):
    """One rig of the mismatched family (tests/host/rigfamily.py: a stiffer loop, an
    oil column at 96 Hz near the valve, a damper, 9 um LVDT noise) over vcan with
    `ilcrig identify` and `ilcrig correct` at their defaults: the bounds of
    tests/host/test_robust_correction.py (rig 0 never 0.5 points below uncorrected,
    >= 97 % where uncorrected was below, >= 99.5 % by rig 3). A 5 s pink reference
    keeps the VM's plays short. rig03 is one of the family's linear rigs and stays the
    same rig now that a third of the family is hydraulic (those slots draw from their
    own seeded stream); drawing slot 1, a hydraulic rig, runs build/rigsim --capacity."""
    import sys

    sys.path.insert(0, str(ROOT / "tests" / "host"))
    import rigfamily

    rig = rigfamily.draw(4)[3]
    assert not rig.drifts
    plant = tmp_path / "rig03.ini"
    plant.write_text(rig.plant_text(0))
    node = 3
    with targets.TargetProcess(vcan[0], node=node, plant=plant):
        bus = [*BUS, "--node", str(node)]
        model = tmp_path / "m.json"
        assert cli.main(["identify", *bus, "-o", str(model)]) == 0
        ref = signals.reference_set(duration_s=5.0)["pink"]
        io.write_signal(tmp_path / "pink.csv", ref, 1000.0)
        assert cli.main(["play", str(tmp_path / "pink.csv"), *bus,
                         "-o", str(tmp_path / "unc.csv")]) == 0
        unc = metrics.fit(io.read_signal(tmp_path / "unc.csv").samples, ref)
        summary = tmp_path / "s.json"
        assert cli.main(["correct", str(tmp_path / "pink.csv"), "--model", str(model), *bus,
                         "-o", str(tmp_path / "d.csv"), "--summary", str(summary)]) == 0
    s = json.loads(summary.read_text())
    rig_fits = [it["fit"] for it in s["iterations"] if it["source"] == "rig"]
    ROWS.append(f"{'pink, rig03':<14} uncorrected {unc:8.3f} | rig "
                + " ".join(f"{f:8.3f}" for f in rig_fits))
    print("\nfit % per iteration\n" + "\n".join(ROWS))
    assert rig_fits[0] >= unc - 0.5
    assert unc >= 97.0 or rig_fits[0] >= 97.0
    assert max(rig_fits[:4]) >= 99.5, rig_fits
