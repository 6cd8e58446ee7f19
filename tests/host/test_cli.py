"""The ilcrig command off-line (no bus) and against the protocol stand-in.

The CLI runs in-process through ``ilcrig.cli.main(argv)``, which returns the
exit code.
"""

from __future__ import annotations

import json
import time
import uuid

import numpy as np
import pytest

from ilcrig import cli, io, signals, workflow
from conftest import rigsim
from fake_target import FakeTarget

RATE = 1000.0


def _play(u):
    return rigsim(u)


@pytest.fixture(scope="module")
def recorded(tmp_path_factory):
    d = tmp_path_factory.mktemp("rec")
    assert cli.main(["stimulus", "multisine", "--duration", "20", "--seed", "11",
                     "-o", str(d / "u.csv")]) == 0
    u = io.read_signal(d / "u.csv").samples
    io.write_signal(d / "y.rsp", _play(u), RATE)
    return d


@pytest.fixture(scope="module")
def model_file(recorded):
    m = recorded / "model.json"
    rc = cli.main(["identify", "--drive", str(recorded / "u.csv"), "--response",
                   str(recorded / "y.rsp"), "-o", str(m)])
    assert rc == 0
    return m


def test_stimulus_kinds_and_formats(tmp_path):
    for kind, ext in (("multisine", "csv"), ("pink", "drv"), ("road", "npz")):
        p = tmp_path / f"{kind}.{ext}"
        assert cli.main(["stimulus", kind, "--duration", "2", "--rate", "500", "-o", str(p)]) == 0
        ch = io.read_signal(p)
        assert ch.rate_hz == 500 and ch.samples.size == 1000
    x = io.read_signal(tmp_path / "pink.drv").samples
    assert np.sqrt(np.mean(x ** 2)) == pytest.approx(1.5, rel=1e-3)  # pink: 1.5 mm rms


def test_identify_offline_writes_the_model(model_file, capsys):
    d = json.loads(model_file.read_text())
    for key in ("na", "nb", "nk", "a", "b", "rate_hz", "validation_fit", "stimulus", "created"):
        assert key in d
    assert d["rate_hz"] == RATE and len(d["a"]) == d["na"] + 1 and len(d["b"]) == d["nb"]
    assert d["validation_fit"] > 99.0
    assert d["stimulus"]["kind"] == "file"


def test_correct_offline_summary_and_report(model_file, tmp_path, capsys):
    ref = signals.reference_set(duration_s=10)["pink"]
    io.write_signal(tmp_path / "pink.csv", ref, RATE)
    out, summ, rep = tmp_path / "drive.drv", tmp_path / "s.json", tmp_path / "rep"
    rc = cli.main(["correct", str(tmp_path / "pink.csv"), "--model", str(model_file),
                   "--offline", "-o", str(out), "--summary", str(summ), "--report", str(rep)])
    text = capsys.readouterr().out
    assert rc == 0, text
    s = json.loads(summ.read_text())
    assert set(s) == {"reference", "rate_hz", "model", "iterations", "final_fit_rig"}
    assert s["reference"] == "pink" and s["rate_hz"] == RATE and s["final_fit_rig"] is None
    assert set(s["model"]) == {"na", "nb", "nk"}
    its = s["iterations"]
    assert [it["index"] for it in its] == [0, 1, 2, 3]
    assert all(it["source"] == "model" for it in its)
    assert its[0]["fit"] < 99 and max(it["fit"] for it in its[1:]) >= 99.9
    assert all(set(it) == {"index", "source", "fit", "predicted_fit", "level", "rms_error_mm"}
               for it in its)
    assert all(it["level"] == 1.0 and abs(it["predicted_fit"] - it["fit"]) < 1e-9 for it in its)
    assert "|     model |" not in text and "pink |         3 |  model |" in text
    drive = io.read_signal(out)
    assert drive.name == "drive" and drive.samples.size == ref.size
    assert (rep / "index.html").is_file() and (rep / "README.md").is_file()
    assert len(list(rep.glob("pink_model*.png"))) == 4
    assert (rep / "pink_predicted.png").is_file() and (rep / "pink_frf.png").is_file()


@pytest.mark.parametrize("setup, match", [
    ("nan", r"ref\.csv: line 5: displacement_mm is not finite"),
    ("rate", r"ref\.csv: sample rate 500 Hz differs from the expected 1000 Hz"),
    ("channel", r"ref\.csv: no channel named 'force'"),
    ("model", r"m\.json: key 'nk' is missing"),
])
def test_bad_input_exits_2_without_output(model_file, tmp_path, capsys, setup, match):
    ref = tmp_path / "ref.csv"
    io.write_signal(ref, np.sin(np.arange(2000) / 30.0), 500.0 if setup == "rate" else RATE)
    model = model_file
    extra = []
    if setup == "nan":
        lines = ref.read_text().splitlines()
        lines[4] = lines[4].split(",")[0] + ",nan"
        ref.write_text("\n".join(lines) + "\n")
    elif setup == "channel":
        extra = ["--signal", "force"]
    elif setup == "model":
        d = json.loads(model_file.read_text())
        del d["nk"]
        model = tmp_path / "m.json"
        model.write_text(json.dumps(d))
    out = tmp_path / "drive.csv"
    rc = cli.main(["correct", str(ref), "--model", str(model), "--offline", "-o", str(out),
                   "--summary", str(tmp_path / "s.json"), *extra])
    err = capsys.readouterr().err
    assert rc == 2
    assert err.count("\n") == 1 and __import__("re").search(match, err), err
    assert not out.exists() and not (tmp_path / "s.json").exists()


def test_usage_errors_exit_2(capsys):
    assert cli.main(["correct"]) == 2
    assert cli.main(["identify", "--drive", "u.csv"]) == 2
    assert "needs both --drive and --response" in capsys.readouterr().err


def test_ctrl_c_exits_130_without_output(model_file, tmp_path, monkeypatch, capsys):
    io.write_signal(tmp_path / "r.csv", np.sin(np.arange(3000) / 30.0), RATE)

    def interrupted(*a, **k):
        raise KeyboardInterrupt
    monkeypatch.setattr(workflow, "run_correction", interrupted)
    out = tmp_path / "d.csv"
    rc = cli.main(["correct", str(tmp_path / "r.csv"), "--model", str(model_file), "--offline",
                   "-o", str(out)])
    assert rc == 130 and not out.exists()
    assert "interrupted" in capsys.readouterr().err


# ---------------------------------------------------------------- over a bus

@pytest.fixture
def channel():
    return f"fake-{uuid.uuid4().hex[:8]}"


def test_no_target_exits_3(tmp_path, channel, capsys):
    io.write_signal(tmp_path / "d.csv", np.zeros(100), RATE)
    rc = cli.main(["play", str(tmp_path / "d.csv"), "-o", str(tmp_path / "y.csv"),
                   "--interface", "virtual", "--channel", channel, "--timeout", "0.3"])
    assert rc == 3 and not (tmp_path / "y.csv").exists()
    assert "no target answering" in capsys.readouterr().err


@pytest.mark.parametrize("inject", [None, {"drop": 100}])
def test_play_over_the_virtual_bus(tmp_path, channel, capsys, inject):
    tgt = FakeTarget(channel, inject=inject)
    tgt.start()
    try:
        u = 3 * np.sin(np.arange(2000) / 40.0)
        io.write_signal(tmp_path / "d.csv", u, RATE)
        out = tmp_path / "y.rsp"
        rc = cli.main(["play", str(tmp_path / "d.csv"), "-o", str(out), "--interface",
                       "virtual", "--channel", channel, "--timeout", "0.5"])
    finally:
        tgt.close()
    if inject is None:
        assert rc == 0 and io.read_signal(out).samples.size == u.size
    else:
        assert rc == 3 and not out.exists()
        assert "response frame lost: SEQ 100 (samples 200-201)" in capsys.readouterr().err


@pytest.mark.parametrize("ext", [".csv", ".rsp"])
def test_play_force_writes_the_load_cell_as_a_second_channel(tmp_path, channel, capsys, ext):
    """--force: displacement_mm and force_N of the same ticks; a rig without a
    load cell is one error and no file."""
    tgt = FakeTarget(channel, load_cell_n_per_mm=200.0)
    tgt.start()
    try:
        u = 3 * np.sin(np.arange(2001) / 40.0)
        io.write_signal(tmp_path / "d.csv", u, RATE)
        out = tmp_path / f"y{ext}"
        rc = cli.main(["play", str(tmp_path / "d.csv"), "--force", "-o", str(out),
                       "--interface", "virtual", "--channel", channel, "--timeout", "0.5"])
    finally:
        tgt.close()
    assert rc == 0, capsys.readouterr().err
    y, f = io.read_channels(out)
    assert (y.column, f.column) == ("displacement_mm", "force_N")
    assert y.samples.size == f.samples.size == u.size
    # the stand-in's spring: -200 N/mm on its position, 4 N wire steps (RPC III
    # SHORT_INTEGER rounds on top)
    np.testing.assert_allclose(f.samples, -200.0 * y.samples, atol=2.0 + 200 * 0.005 + 1.0)
    assert np.ptp(f.samples) > 1000.0
    assert "(displacement_mm, force_N)" in capsys.readouterr().out

    tgt = FakeTarget(channel + "n")
    tgt.start()
    try:
        out = tmp_path / f"n{ext}"
        rc = cli.main(["play", str(tmp_path / "d.csv"), "--force", "-o", str(out),
                       "--interface", "virtual", "--channel", channel + "n", "--timeout", "0.5"])
    finally:
        tgt.close()
    err = capsys.readouterr().err
    assert rc != 0 and not out.exists()
    assert len(err.strip().splitlines()) == 1 and "has no load cell" in err


def test_ctrl_c_mid_play_says_so_when_the_target_does_not_confirm_the_stop(
        tmp_path, channel, capsys, monkeypatch):
    """"The target was stopped" only when its status said so."""
    tgt = FakeTarget(channel, inject={"ignore_stop": True})

    def progress(self, done, total):
        if done >= 1000:
            raise KeyboardInterrupt
    monkeypatch.setattr(cli._ProgressBar, "__call__", progress)
    tgt.start()
    try:
        io.write_signal(tmp_path / "d.csv", 3 * np.sin(np.arange(6000) / 40.0), RATE)
        rc = cli.main(["play", str(tmp_path / "d.csv"), "-o", str(tmp_path / "y.csv"),
                       "--interface", "virtual", "--channel", channel, "--timeout", "0.5"])
    finally:
        tgt.close()
    err = capsys.readouterr().err
    assert rc == 130 and not (tmp_path / "y.csv").exists()
    assert len(err.strip().splitlines()) == 1, err
    assert "STOP was sent but the target did not confirm it" in err
    assert "the target was stopped" not in err


def test_ctrl_c_mid_play_stops_the_target_and_writes_nothing(tmp_path, channel, capsys,
                                                               monkeypatch):
    ticks_at_interrupt = []
    tgt = FakeTarget(channel)

    def progress(self, done, total):
        if done >= 1000 and not ticks_at_interrupt:
            ticks_at_interrupt.append(tgt.tick)
            raise KeyboardInterrupt  # what SIGINT raises in the main thread
    monkeypatch.setattr(cli._ProgressBar, "__call__", progress)
    tgt.start()
    try:
        io.write_signal(tmp_path / "d.csv", 3 * np.sin(np.arange(6000) / 40.0), RATE)
        out = tmp_path / "y.csv"
        rc = cli.main(["play", str(tmp_path / "d.csv"), "-o", str(out), "--interface",
                       "virtual", "--channel", channel, "--timeout", "0.5"])
        # The session's close sends STOP (DONE -> IDLE) and returns; the fake
        # target takes it on its own thread, so its state is read once it has
        # (a loaded machine delays that thread by tens of milliseconds).
        deadline = time.monotonic() + 2.0
        while tgt.state != 0 and time.monotonic() < deadline:
            time.sleep(0.01)
        state, tick = tgt.state, tgt.tick
    finally:
        tgt.close()
    assert rc == 130 and not out.exists()
    assert "interrupted; the target was stopped" in capsys.readouterr().err
    assert ticks_at_interrupt and state == 0  # STOP (DONE), then IDLE on close
    assert tick < 6000  # the drive was cut short, not played out
