"""``ilcrig demo`` without a bus: its tables, report and exit code.

The rig part (``demo.experiment``) is replaced by recorded-looking sections;
the four-poster part (``demo.four_poster``) runs on a stand-in of the target
(the reference plant ``ilcrig._fourposter`` behind ``play_axes``) or is
replaced by a recorded-looking result; the VM stage's results cross the VM
boundary (``_save`` / ``_load``) as they do under hil/with-vcan. The real
experiment runs in ``make demo`` and, piece by piece, in tests/hil.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from ilcrig import _fourposter, cli, demo, session, targets
from ilcrig.errors import NoTargetError


def _section(name, key, config, fits):
    ref = np.sin(np.linspace(0.0, 6.0, 200))
    plays = [{"source": src, "index": i, "drive": ref, "response": ref * f / 100.0,
              "fit": f, "rms_error_mm": 0.01}
             for src, row in fits.items() for i, f in enumerate(row)]
    return {"name": name, "reference_key": key, "config": config,
            "note": "ARX na=2 nb=2 nk=1", "reference": ref, "rate_hz": 1000.0,
            "plays": plays}


@pytest.fixture
def fake_rig(monkeypatch):
    monkeypatch.setattr(session, "vcan_available", lambda channel: True)
    sections: list[dict] = []
    monkeypatch.setattr(demo, "experiment", lambda duration_s, target: sections)
    monkeypatch.setattr(demo, "four_poster", lambda duration_s, target: _fp_result())
    return sections


def _fp_result(ok=True, failure=""):
    """A recorded-looking four-poster result: the road's axis 1 (the plots are slow)."""
    secs = [_section("four-poster road: axis1_m/s2", "road", "four-poster", {"rig": [99.9]})
            | {"unit": "m/s2", "note": "mimo; H 4 x 4"}]
    return {"text": "four-poster: faked\n", "ok": ok, "failure": failure, "sections": secs}


def test_demo_prints_paper_tables_and_writes_report(fake_rig, tmp_path, capsys):
    fake_rig += [
        _section("pink", "pink", "default", {"model": [74.9, 100.0, 100.0], "rig": [99.9]}),
        _section("pink, damper", "pink", "damper", {"model": [73.1, 100.0], "rig": [99.4, 99.9]}),
    ]
    rc = cli.main(["demo", "--report", str(tmp_path / "rep")])
    out = capsys.readouterr().out
    assert rc == 0
    # our fit next to the paper's: pink uncorrected 72.99 %, damper corrected 87.87 %
    assert "          0 |  model |       74.900 |      72.990" in out
    assert "          0 |    rig |       99.400 |      87.870" in out
    assert "pink               |      74.900 |       100.000 |" in out
    assert (tmp_path / "rep" / "index.html").is_file()
    assert (tmp_path / "rep" / "pink__damper_rig1.png").stat().st_size > 1000


def test_a_failed_experiment_fails_the_demo(fake_rig, tmp_path, capsys):
    fake_rig += [
        _section("multisine", "multisine", "default", {}),
        _section("road", "road", "default", {"model": [93.9, 99.99], "rig": [99.99]}),
    ]
    fake_rig[0]["note"] = "ARX na=2 nb=2 nk=1; FAILED: no target answering"
    rc = cli.main(["demo", "--report", str(tmp_path / "rep")])
    cap = capsys.readouterr()
    assert rc == cli.EXIT_RIG == 3
    assert "multisine          | failed: ARX na=2 nb=2 nk=1; FAILED: no target" in cap.out
    assert cap.err.strip().splitlines()[-1] == (
        "ilcrig demo: error: 1 of 3 experiments failed (multisine); see the table above")
    assert (tmp_path / "rep" / "road_rig0.png").is_file()  # the rest is still reported


def test_a_four_poster_below_99_fails_the_demo(fake_rig, monkeypatch, tmp_path, capsys):
    fake_rig.append(_section("road", "road", "default", {"model": [93.9, 99.99], "rig": [99.99]}))
    monkeypatch.setattr(demo, "four_poster",
                        lambda duration_s, target: _fp_result(False, "MIMO below 99 % by rig 3"))
    rc = cli.main(["demo", "--report", str(tmp_path / "rep")])
    err = capsys.readouterr().err.strip().splitlines()[-1]
    assert rc == 3
    assert err == ("ilcrig demo: error: 1 of 2 experiments failed (four-poster (MIMO below "
                   "99 % by rig 3)); see the table above")


class _StandIn:
    """The four-poster target as the demo sees it: ``Rig.open`` gives this, its
    ``play_axes`` plays the reference plant at the target's 500 Hz."""

    rate_hz, axes = 500.0, 4

    def __init__(self):
        self.plant = _fourposter.FourPoster(self.rate_hz, seed=2)
        self.plays = []

    def play_axes(self, drive, accel=False):
        self.plays.append((drive.shape, accel))
        return session.AxesPlay(self.plant.platens(drive), self.plant(drive) if accel else None)

    def read_param(self, name, axis=1):  # four-poster.ini's
        weights = (1.0, -1.0, -1.0, 1.0)
        return {"LIMIT_STROKE": 250.0, "LIMIT_VELOCITY": 9000.0, "LIMIT_WARP": 20.0,
                "WARP_WEIGHT": weights[axis - 1]}[name]

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        pass


@pytest.fixture
def stand_in(monkeypatch):
    """The four-poster's target process and rig replaced: (rig, started targets' kwargs)."""
    rig, started = _StandIn(), []

    class Process:
        def __init__(self, channel, **kw):
            started.append({"channel": channel, **kw})

        def __enter__(self):
            return self

        def __exit__(self, *exc):
            pass

    monkeypatch.setattr(targets, "TargetProcess", Process)
    monkeypatch.setattr(session.Rig, "open", staticmethod(lambda *a, **kw: rig))
    return rig, started


def _table(text):
    rows = [ln.split("|") for ln in text.splitlines() if ln.count("|") == 4]
    return {(r[0].strip(), r[1].strip(), r[2].strip()): [float(x) for x in r[3].split()]
            for r in rows[1:]}


def test_the_four_poster_part_on_its_target(stand_in, capsys):
    rig, started = stand_in
    fp = demo.four_poster(5.0, "/x/rigtarget")
    assert fp["ok"] and fp["failure"] == ""
    assert started == [{"channel": "vcan0", "node": 3, "target": "/x/rigtarget",
                        "plant": Path(demo.__file__).parents[3] / "hil/plants/four-poster.ini"}]
    # the identification: 4 experiments of 3 periods of 4 s at 500 Hz, the spindles
    assert rig.plays[0] == ((4 * 3 * 2000, 4), True)
    table = _table(fp["text"])
    assert len(table) == 2 * (4 + 4 + 4)  # road, pink: model 0..3 + rig 0..3 (mimo), rig 0..3
    for key in ("road", "pink"):
        assert min(table[key, "mimo", "rig 3"]) >= 99.0
        assert len(table[key, "per-channel", "rig 3"]) == 4
    assert len(rig.plays) == 1 + 2 * (4 + 4)
    assert all(shape == (2500, 4) and accel for shape, accel in rig.plays[1:])
    secs = fp["sections"]
    assert [s["name"] for s in secs] == [f"four-poster {k}: axis{a}_m/s2"
                                         for k in ("road", "pink") for a in range(1, 5)]
    assert all(len(s["plays"]) == 1 and s["unit"] == "m/s2" and s["rate_hz"] == 500.0
               for s in secs)
    assert secs[0]["plays"][0]["source"] == "rig" and secs[0]["plays"][0]["drive"].shape == (2500,)
    out = capsys.readouterr().out
    assert "worst channel by rig 3" in out and "four-poster part:" in out


def test_a_four_poster_without_its_target_fails_the_part(stand_in, monkeypatch, capsys):
    def gone(*a, **kw):
        raise NoTargetError("no target answering on vcan0 node 3")

    monkeypatch.setattr(session.Rig, "open", staticmethod(gone))
    fp = demo.four_poster(5.0, None)
    assert not fp["ok"] and fp["sections"] == []
    assert fp["failure"] == "FAILED: no target answering on vcan0 node 3"
    assert "four-poster: FAILED: no target answering" in capsys.readouterr().out


def _same_sections(a, b):
    assert len(a) == len(b)
    for x, y in zip(a, b, strict=True):
        assert (x.name, x.rate_hz, x.note, x.unit) == (y.name, y.rate_hz, y.note, y.unit)
        np.testing.assert_array_equal(x.reference, y.reference)
        assert len(x.plays) == len(y.plays)
        for p, q in zip(x.plays, y.plays, strict=True):
            for f in dataclasses.fields(p):
                np.testing.assert_array_equal(getattr(p, f.name), getattr(q, f.name))


def test_the_results_cross_the_vm_boundary(stand_in, tmp_path):
    results = {
        "experiments": [
            _section("pink", "pink", "default", {"model": [74.9, 100.0], "rig": [99.9]}),
            _section("multisine", "multisine", "default", {}),  # failed: no plays
        ],
        "four_poster": demo.four_poster(3.0, None),
    }
    demo._save(results, tmp_path / "r.npz")
    back = demo._load(tmp_path / "r.npz")
    fp, fp_back = results["four_poster"], back["four_poster"]
    assert {k: fp_back[k] for k in ("text", "ok", "failure")} == {
        k: fp[k] for k in ("text", "ok", "failure")}
    assert demo.tables(back["experiments"]) == demo.tables(results["experiments"])
    for key in ("experiments", "four_poster"):
        secs = results[key] if key == "experiments" else fp["sections"]
        secs_back = back[key] if key == "experiments" else fp_back["sections"]
        _same_sections(demo._sections(secs_back), demo._sections(secs))
    assert [s.unit for s in demo._sections(fp_back["sections"])] == ["m/s2"] * 8
    assert [s.name for s in demo._sections(back["experiments"])] == ["pink"]


def test_the_demo_through_the_vm_stage(monkeypatch, tmp_path, capsys):
    """No vcan here: the rig work runs in `with-vcan ... demo --results FILE`, the
    report is made from FILE outside."""
    monkeypatch.setattr(session, "vcan_available", lambda channel: False)
    monkeypatch.delenv("ILCRIG_IN_VM", raising=False)
    calls = []

    def vm(cmd):
        calls.append(cmd)
        stage = {"experiments": [_section("road", "road", "default",
                                          {"model": [93.9, 99.99], "rig": [99.99]})],
                 "four_poster": _fp_result()}
        demo._save(stage, Path(cmd[cmd.index("--results") + 1]))
        return 0

    monkeypatch.setattr(demo.subprocess, "call", vm)
    wv = tmp_path / "with-vcan"
    wv.write_text("#!/bin/sh\n")
    wv.chmod(0o755)
    rc = cli.main(["demo", "--report", str(tmp_path / "rep"), "--with-vcan", str(wv),
                   "--duration", "7"])
    out = capsys.readouterr().out
    assert rc == 0
    [cmd] = calls
    assert cmd[:2] == [str(wv), "--timeout"] and cmd[-2:] == ["--duration", "7.0"]
    assert not Path(cmd[cmd.index("--results") + 1]).exists()  # removed after loading
    assert "running the rig part inside" in out
    rep = tmp_path / "rep"
    assert "four-poster: faked" in (rep / "README.md").read_text()
    assert (rep / "four_poster_road__axis1_m_s2_rig0.png").stat().st_size > 1000
    assert (rep / "road_rig0.png").is_file()
