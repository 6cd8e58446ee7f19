"""``ilcrig identify --axes N`` and ``correct`` with a multi-axis model, on the rig over
the bus: the stand-in target's N-axis mode (fake_target.py) on python-can's virtual bus.

The four-poster case (N = 4): identify every axis's position from orthogonal
multisines played on the four axes together, then correct a four-channel
reference on the rig; and the remote sensors (``--measure accel``) of a
two-axis target, whose coupled corners are what a multi-axis model is for.
"""

from __future__ import annotations

import json
import uuid

import numpy as np
import pytest

from ilcrig import cli, io, multiaxis, signals

RATE = 1000.0


@pytest.fixture
def channel():
    return f"fake-{uuid.uuid4().hex[:8]}"


def _bus(channel):
    return ["--interface", "virtual", "--channel", channel, "--timeout", "1"]


def _stimulus(path, axes):
    assert cli.main(["stimulus", "multisine", "--axes", str(axes), "--period", "1",
                     "--periods", "3", "--band", "1:100", "--rms", "2", "-o", str(path)]) == 0


def _identify(tmp_path, channel, axes, *extra):
    """``ilcrig identify --axes N --stimulus`` on the rig: (exit status, model.json path)."""
    _stimulus(tmp_path / "id.csv", axes)
    m = tmp_path / "m.json"
    return cli.main(["identify", "--axes", str(axes), "--stimulus", str(tmp_path / "id.csv"),
                     *extra, *_bus(channel), "-o", str(m)]), m


def test_identify_and_correct_four_axes_on_the_rig(tmp_path, channel, capsys, fake_target):
    tgt = fake_target(channel, axes=4)
    rc, m = _identify(tmp_path, channel, 4)
    out = capsys.readouterr()
    assert rc == 0, out.err
    rec = json.loads(m.read_text())
    assert rec["kind"] == "mimo"
    assert rec["inputs"] == rec["outputs"] == [f"axis{a}_mm" for a in range(1, 5)]
    assert rec["stimulus"]["measure"] == "position" and "node 1" in rec["stimulus"]["rig"]
    assert tgt.tick == 12000  # 4 experiments x 3 periods x 1 s, played once

    x = np.column_stack([signals.pink_noise(RATE, 3.0, band_hz=(3.0, 30.0), rms_mm=2.0,
                                            taper_s=0.5, seed=s) for s in range(4)])
    io.write_channels(tmp_path / "ref.csv",
                      [io.Channel(x[:, a], RATE, f"axis{a + 1}", "mm") for a in range(4)])
    drive, summ = tmp_path / "drive.csv", tmp_path / "s.json"
    rc = cli.main(["correct", str(tmp_path / "ref.csv"), "--model", str(m),
                   "--model-iterations", "2", "--iterations", "2", *_bus(channel),
                   "-o", str(drive), "--summary", str(summ)])
    out = capsys.readouterr()
    assert rc == 0, out.err
    s = json.loads(summ.read_text())
    rig = [it for it in s["iterations"] if it["source"] == "rig"]
    assert [it["index"] for it in rig] == [0, 1, 2]
    assert set(rig[-1]["fits"]) == {f"axis{a}_mm" for a in range(1, 5)}
    assert s["final_fit_rig"] is not None and s["final_fit_rig"] >= 99.0
    assert "rig fit, worst channel" in out.out
    u = io.read_channels(drive)
    assert [c.column for c in u] == [f"axis{a}_mm" for a in range(1, 5)]
    assert all(c.samples.size == 3000 for c in u)
    # two host sessions on one target: the second's heartbeat restarts its
    # counter before its RESET resynchronises (PROTOCOL.md), nothing else
    assert [e for e in tgt.errors if "RIG_HEARTBEAT" not in e] == []


def test_identify_the_remote_sensors_of_two_axes(tmp_path, channel, capsys, fake_target):
    fake_target(channel, axes=2)
    rc, m = _identify(tmp_path, channel, 2, "--measure", "both")
    assert rc == 0, capsys.readouterr().err
    rec = json.loads(m.read_text())
    assert rec["outputs"] == list(multiaxis.rig_outputs(2, "both"))
    assert rec["outputs"] == ["axis1_mm", "axis2_mm", "axis1_m/s2", "axis2_m/s2"]
    h = np.array(rec["h_re"]) + 1j * np.array(rec["h_im"])  # (f, n_y, n_u)
    # the stand-in's coupling: corner 1's sensor sees axis 2 at a quarter of axis 1
    ratio = np.abs(h[:, 2, 1]) / np.abs(h[:, 2, 0])
    assert np.median(ratio) == pytest.approx(0.25, rel=0.05)
    assert np.median(np.abs(h[:, 0, 1]) / np.abs(h[:, 0, 0])) < 0.01  # positions uncoupled


def test_the_rig_must_have_the_models_axes(tmp_path, channel, capsys, fake_target):
    tgt = fake_target(channel, axes=4)
    rc = cli.main(["identify", "--axes", "3", *_bus(channel), "-o", str(tmp_path / "m.json")])
    err = capsys.readouterr().err
    assert rc == 2 and "--axes 3: the target on" in err and "has 4 axes (its AXES)" in err
    assert not (tmp_path / "m.json").exists()
    one = fake_target(channel + "1")
    rc = cli.main(["identify", "--axes", "2", *_bus(channel + "1"), "-o", str(tmp_path / "m.json")])
    err = capsys.readouterr().err
    assert rc == 2 and "has one axis (its AXES): identify it without --axes" in err
    assert tgt.tick == one.tick == 0  # nothing was played
