"""Session layer against a protocol stand-in on python-can's virtual bus.

The same host code runs against the real ``rigtarget`` over vcan in tests/hil.
"""

from __future__ import annotations

import re
import subprocess
import sys
import time
import uuid
from pathlib import Path

import can
import numpy as np
import pytest

from ilcrig import protocol, session, targets
from ilcrig.errors import CaptureError, InputError, NoTargetError, RigError, TargetFaultError

from fake_target import DEFAULT_PARAMS, FakeTarget

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture
def channel():
    return f"fake-{uuid.uuid4().hex[:8]}"


def _expected(u, alpha=0.3):
    counts = np.round(np.asarray(u) / 0.01)
    x, up, out = 0.0, 0.0, []
    for c in counts:
        x += alpha * (up - x)
        up = c / 100.0
        out.append(round(x * 100) / 100)
    return np.array(out)


def _open(channel, **kw):
    bus = can.Bus(interface="virtual", channel=channel)
    return session.Rig(bus, own_bus=True, timeout_s=kw.pop("timeout_s", 1.0), **kw)


@pytest.mark.parametrize("n", [5000, 4999, 1])
def test_play_returns_the_response_and_checks_e2e(channel, n):
    tgt = FakeTarget(channel)
    tgt.start()
    try:
        with _open(channel) as rig:
            assert rig.rate_hz == 1000.0 and rig.capacity == 2048
            u = 10 * np.sin(np.arange(n) / 50.0)
            seen: list[tuple[int, int]] = []
            y = rig.play(u, progress=lambda done, total: seen.append((done, total)))
            held: list[tuple[int, int]] = []
            rig.on_progress = lambda done, total: held.append((done, total))
            y2 = rig(u)  # the plant callable, a second play from the same state
        np.testing.assert_allclose(y, _expected(u), atol=1e-9)
        np.testing.assert_array_equal(y, y2)
        assert seen[-1] == (n, n) and held[-1] == (n, n)
        assert [d for d, _ in seen] == sorted(d for d, _ in seen)
        assert tgt.errors == []
        assert tgt.heartbeats > 0
        assert tgt.state == 0
    finally:
        tgt.close()


@pytest.mark.parametrize("n", [3000, 2999])
def test_play_with_force_records_the_load_cell(channel, n):
    """The force channel: STREAM_FORCE on for the play, every RIG_FORCE frame
    checked and stored by SEQ, the DBC's 4 N scale applied, the stream off
    again afterwards; a plain play in between sees no force frames."""
    tgt = FakeTarget(channel, load_cell_n_per_mm=150.0)
    tgt.start()
    try:
        with _open(channel) as rig:
            u = 10 * np.sin(np.arange(n) / 50.0)
            y, f = rig.play_with_force(u)
            assert tgt.params[tgt.param_ids["STREAM_FORCE"]] == 0
            frames = tgt.force_frames
            y2 = rig.play(u)
            assert tgt.force_frames == frames == (n + 1) // 2
        np.testing.assert_allclose(y, _expected(u), atol=1e-9)
        np.testing.assert_array_equal(y, y2)
        assert f.shape == (n,)
        x = np.empty(n)  # the stand-in's unquantised position
        xs, up = 0.0, 0.0
        for i, c in enumerate(np.round(u / 0.01)):
            xs += 0.3 * (up - xs)
            up = c / 100.0
            x[i] = xs
        np.testing.assert_array_equal(f, 4.0 * np.round(-150.0 * x / 4.0))
        assert np.ptp(f) > 2000.0
        assert tgt.errors == []
    finally:
        tgt.close()


def test_play_with_force_refusals(channel):
    """No load cell: one error naming it, nothing recorded; a lost force frame
    is refused like a lost response frame."""
    tgt = FakeTarget(channel)
    tgt.start()
    try:
        with _open(channel) as rig:
            with pytest.raises(RigError, match=r"has no load cell .*load_cell.capacity_kn"):
                rig.play_with_force(np.ones(100))
            assert rig.play(np.ones(100))[-1] == pytest.approx(1.0, abs=0.01)
    finally:
        tgt.close()
    tgt = FakeTarget(channel + "b", load_cell_n_per_mm=10.0, inject={"drop_force": 30})
    tgt.start()
    try:
        with _open(channel + "b", timeout_s=0.5) as rig:
            with pytest.raises(
                CaptureError, match=r"force frame lost: SEQ 30 \(samples 60-61\) never arrived"
            ):
                rig.play_with_force(np.ones(2000))
    finally:
        tgt.close()


@pytest.mark.parametrize("periodic_only", [False, True])
def test_plays_with_and_without_a_status_on_each_change(channel, periodic_only):
    """A target that sends its status only every 50 ms (no status at once on a
    change of state, as before issue 16) plays the same; a FAULT left by a play
    is RESET before the next one (the last status is no IDLE to trust)."""
    inject = {"periodic_status_only": True} if periodic_only else {}
    tgt = FakeTarget(channel, inject=inject)
    tgt.start()
    try:
        with _open(channel) as rig:
            u = 10 * np.sin(np.arange(3000) / 50.0)
            for _ in range(2):
                np.testing.assert_allclose(rig.play(u), _expected(u), atol=1e-9)
            tgt.inject["fault"] = 100
            with pytest.raises(TargetFaultError):
                rig.play(u)
            assert rig.state == session.State.FAULT
            del tgt.inject["fault"]
            np.testing.assert_allclose(rig.play(u), _expected(u), atol=1e-9)
        assert tgt.errors == []
        assert tgt.state == 0
    finally:
        tgt.close()


def test_a_fault_after_the_last_response_is_a_fault(channel):
    """A limit at the drive's last sample: the target goes to FAULT instead of
    DONE after the last response frame; the play says so (not "no target")."""
    tgt = FakeTarget(channel, inject={"fault_at_end": True})
    tgt.start()
    try:
        with _open(channel) as rig:
            with pytest.raises(TargetFaultError, match=r"STROKE_LIMIT.* at sample 3000 of 3000"):
                rig.play(np.ones(3000))
    finally:
        tgt.close()


def test_a_stale_idle_status_is_not_trusted(channel):
    """The last status seen said IDLE, but long ago, and the target has gone to
    FAULT since without a word: the next play waits for a status, sees FAULT
    and RESETs, rather than sending ARM to a target that ignores it. A status
    that waited in the socket counts by its receive time."""
    tgt = FakeTarget(channel)
    tgt.start()
    try:
        with _open(channel) as rig:
            u = 10 * np.sin(np.arange(2000) / 50.0)
            rig.play(u)
            assert rig._state_is((session.State.IDLE,))
            tgt.inject["mute_status"] = True
            time.sleep(0.3)  # 6 status periods: what the host saw is stale
            tgt.state, tgt.faults = 4, 1 << 2  # SHUTDOWN, say
            assert not rig._state_is((session.State.IDLE,))
            del tgt.inject["mute_status"]
            np.testing.assert_allclose(rig.play(u), _expected(u), atol=1e-9)
            old = rig._frame("RIG_STATUS", {"STATE": 0, "FAULTS": 0, "FREE_SAMPLES": 2048,
                                            "RAMPING": 0, "FAULT_AXIS": 0, "TICK": 0})
            old.timestamp = time.time() - 1.0  # received a second ago
            rig._decode(old)
            assert rig.state == session.State.IDLE
            assert not rig._state_is((session.State.IDLE,))
            old.timestamp = time.time()
            rig._decode(old)
            assert rig._state_is((session.State.IDLE,))
    finally:
        tgt.close()


def test_node_offset(channel):
    tgt = FakeTarget(channel, node=3)
    tgt.start()
    try:
        with pytest.raises(NoTargetError, match="node 1"):
            _open(channel, node=1, timeout_s=0.3)
        with _open(channel, node=3) as rig:
            y = rig.play(np.ones(100))
        assert y[-1] == pytest.approx(1.0, abs=0.01)
    finally:
        tgt.close()


@pytest.mark.parametrize("inject, err, match", [
    ({"drop": 40}, CaptureError, r"response frame lost: SEQ 40 \(samples 80-81\) never arrived"),
    ({"dup": 40}, CaptureError, r"response frame SEQ 40 duplicated: .* \(at samples 82-83\)"),
    ({"swap": 40}, CaptureError, r"out of order: SEQ 40 \(samples 80-81\) arrived after SEQ 41"),
    ({"stall": 40}, CaptureError, r"response stream stalled at sample 80"),
    ({"crc": 40}, CaptureError, r"^response frame with a bad CRC where SEQ 40 \(samples 80-81\) was"),
    ({"dlc": 40}, CaptureError, r"^response frame with a bad DLC where SEQ 40 \(samples 80-81\) was"),
    ({"fault": 100}, TargetFaultError, r"went to FAULT \(UNDERRUN\) at sample 100 of 5000"),
])
def test_invalid_captures_are_refused(channel, inject, err, match):
    tgt = FakeTarget(channel, inject=inject)
    tgt.start()
    try:
        with _open(channel, timeout_s=0.5) as rig:
            with pytest.raises(err, match=match) as exc:
                rig.play(np.zeros(5000) + 1.0)
            assert isinstance(exc.value, RigError)
    finally:
        tgt.close()
    assert tgt.state in (3, 0, 4)  # the host sent STOP (or the target faulted)


@pytest.mark.parametrize("drops, said", [((5, 12), True), ((5, 5), False), ((None, None), False)])
def test_a_fault_names_the_frames_the_kernel_dropped(channel, monkeypatch, drops, said):
    counts = iter(drops)
    monkeypatch.setattr(session, "_softnet_drops", lambda: next(counts))
    monkeypatch.setattr(session, "_netdev_backlog", lambda: 1000)
    tgt = FakeTarget(channel, inject={"fault": 100})
    tgt.start()
    try:
        with _open(channel, timeout_s=0.5) as rig:
            with pytest.raises(TargetFaultError) as exc:
                rig.play(np.zeros(5000) + 1.0)
    finally:
        tgt.close()
    msg = str(exc.value)
    assert "at sample 100 of 5000; capture refused" in msg
    tail = ("; the kernel dropped 7 received frames during the play (all interfaces; "
            "net.core.netdev_max_backlog = 1000)")
    assert msg.endswith(tail) if said else "dropped" not in msg


def test_softnet_drops_sums_the_second_column_over_cpus(tmp_path, monkeypatch):
    f = tmp_path / "softnet_stat"
    f.write_text("0000a1b2 0000000a 00000003 00000000\n00000010 000000ff 00000000 00000000\n")
    monkeypatch.setattr(session, "_SOFTNET_STAT", str(f))
    assert session._softnet_drops() == 0x0A + 0xFF
    f.write_text("zz yy\n")
    assert session._softnet_drops() is None
    monkeypatch.setattr(session, "_SOFTNET_STAT", str(tmp_path / "missing"))
    assert session._softnet_drops() is None


def test_target_gone_mid_drive(channel):
    tgt = FakeTarget(channel, inject={"stall": 40})
    tgt.start()
    with _open(channel, timeout_s=0.5) as rig:
        tgt.stop_evt.set()
        tgt.join(2)
        with pytest.raises(NoTargetError, match="no target answering|stopped answering"):
            rig.play(np.ones(5000))
    tgt.bus.shutdown()


def test_no_target(channel):
    with pytest.raises(NoTargetError, match=r"no target answering .* node 1: RIG_STATUS not seen"):
        _open(channel, timeout_s=0.3)


def test_lost_parameter_requests_are_repeated(channel):
    tgt = FakeTarget(channel, inject={"drop_ack": session.PARAM_ATTEMPTS - 1})
    tgt.start()
    try:
        with _open(channel, timeout_s=0.3) as rig:
            assert tgt.inject["drop_ack"] == 0
            assert rig.read_param("LIMIT_STROKE") == pytest.approx(250.0)
    finally:
        tgt.close()
    tgt = FakeTarget(channel, inject={"drop_ack": 1000})
    tgt.start()
    try:
        with pytest.raises(NoTargetError, match=r"node 1: RIG_PARAM_ACK for \w+ not seen "
                           rf"within 0.3 s \({session.PARAM_ATTEMPTS} requests\)"):
            _open(channel, timeout_s=0.3)
        assert tgt.inject["drop_ack"] == 1000 - session.PARAM_ATTEMPTS
    finally:
        tgt.close()


def test_close_waits_for_the_heartbeat_thread(channel):
    tgt = FakeTarget(channel)
    tgt.start()
    try:
        with _open(channel) as rig:
            task = rig._heartbeat
            assert rig.heartbeat_by == "thread"  # python-can's virtual bus has no kernel BCM
            assert task.thread is not None and task.thread.is_alive()
        assert not task.thread.is_alive()  # no send on the closed bus after close()
    finally:
        tgt.close()


def test_session_log_decodes_with_the_cantools_command(channel, tmp_path):
    """README: `candump -L vcan0 > s.log; cantools decode can_dbc/rig.dbc < s.log`.

    python-can's Logger writes the same candump -L format (tests/hil checks
    a real candump log with cantools' reader in-process).
    """
    log = tmp_path / "s.log"
    spy = can.Bus(interface="virtual", channel=channel, receive_own_messages=False)
    writer = can.Logger(str(log))
    notifier = can.Notifier(spy, [writer])
    tgt = FakeTarget(channel)
    tgt.start()
    try:
        with _open(channel) as rig:
            rig.play(np.ones(50))
    finally:
        tgt.close()
        notifier.stop()
        writer.stop()
        spy.shutdown()
    text = log.read_text()
    assert text.count("\n") > 50 and text.startswith("(")
    exe = Path(sys.executable).parent / "cantools"
    out = subprocess.run([str(exe), "decode", str(protocol.dbc_path())], input=text,
                         capture_output=True, text=True, timeout=60)
    assert out.returncode == 0, out.stderr
    assert "Unknown frame id" not in out.stdout
    for name in ("RIG_COMMAND(", "RIG_HEARTBEAT(", "RIG_DRIVE(", "RIG_RESPONSE(", "RIG_STATUS(",
                 "RIG_PARAM_REQUEST(", "RIG_PARAM_ACK("):
        assert name in out.stdout, f"{name} not decoded"


def test_drive_outside_wire_range(channel):
    tgt = FakeTarget(channel)
    tgt.start()
    try:
        with _open(channel) as rig:
            with pytest.raises(ValueError, match=r"drive sample 2 \(400 mm\) is outside"):
                rig.play([0.0, 1.0, 400.0])
    finally:
        tgt.close()


def test_find_target_explicit_and_env(tmp_path, monkeypatch):
    exe = tmp_path / "rigtarget"
    exe.write_text("#!/bin/sh\n")
    exe.chmod(0o755)
    assert targets.find_target(exe) == exe
    monkeypatch.setenv("ILCRIG_TARGET", str(exe))
    assert targets.find_target() == exe
    monkeypatch.setenv("ILCRIG_TARGET", str(tmp_path / "nope"))
    with pytest.raises(ValueError, match="rigtarget not found"):
        targets.find_target()


def test_every_parameter_of_the_dbc_can_be_read(channel):
    """Rig.read_param knows every PARAM_ID of the DBC (KP, KI, KD, KFF and
    HARD_VALVE were missing: read_param("KP") raised KeyError)."""
    tgt = FakeTarget(channel)
    tgt.start()
    try:
        with _open(channel) as rig:
            req = protocol.load_database().get_message_by_name("RIG_PARAM_REQUEST")
            names = [s.name for s in req.signals if s.multiplexer_ids]
            assert {"KP", "KI", "KD", "KFF", "HARD_VALVE"} <= set(names)
            for name in names:
                scale = req.get_signal_by_name(name).scale
                assert rig.read_param(name) == pytest.approx(DEFAULT_PARAMS[name] * scale), name
            assert rig.read_param("KP") == pytest.approx(0.0028)
            assert rig.write_param("KP", 0.004) == pytest.approx(0.004)
            with pytest.raises(InputError, match="unknown target parameter 'GAIN'"):
                rig.read_param("GAIN")
    finally:
        tgt.close()
    assert tgt.errors == []


def test_parameters_of_an_axis_the_target_lacks(channel):
    """Protocol 3: the host reads the target's AXES; a parameter of an axis
    beyond them is refused before anything is sent, and a target's BAD_AXIS
    (here a shared parameter with AXIS != 0, sent by hand) is named."""
    tgt = FakeTarget(channel)
    tgt.start()
    try:
        with _open(channel) as rig:
            assert rig.axes == 1
            assert rig.read_param("KP", axis=1) == pytest.approx(0.0028)
            for bad in (0, 2, 1.5, True):
                with pytest.raises(InputError, match=r"axis must be 1\.\.1 \(the target's axes\)"):
                    rig.read_param("KP", axis=bad)
            rig.axes = 2  # as if the target had two: the fake answers BAD_AXIS
            with pytest.raises(RigError, match="target refused writing KP of axis 2: BAD_AXIS"):
                rig.write_param("KP", 0.004, axis=2)
            rig.axes = 1
            assert rig.read_param("KP") == pytest.approx(0.0028)
            with pytest.raises(RigError, match="refused writing LIMIT_WARP: UNSUPPORTED"):
                rig.write_param("LIMIT_WARP", 5.0)
    finally:
        tgt.close()
    assert tgt.errors == []


def test_the_fake_targets_defaults_are_the_built_in_ones():
    """The stand-in answers with the built-in defaults (rigsim's one table), which
    are the linear rig's (hil/plants/linear.ini)."""
    out = subprocess.run([str(ROOT / "build" / "rigsim"), "--list-params"], capture_output=True,
                         text=True, check=True).stdout
    default = {}
    for line in out.splitlines():
        cells = [c.strip() for c in line.strip("|").split("|")]
        if len(cells) >= 3 and cells[0].startswith("`"):
            default[cells[0].strip("`")] = float(cells[2])
    assert DEFAULT_PARAMS["RATE_HZ"] == default["rate_hz"]
    assert DEFAULT_PARAMS["KP"] * 1e-9 == pytest.approx(default["controller.kp"])
    assert DEFAULT_PARAMS["KFF"] * 1e-9 == pytest.approx(default["controller.kff"])
    assert DEFAULT_PARAMS["LIMIT_STROKE"] / 1000 == default["actuator.stroke_mm"]
    assert DEFAULT_PARAMS["LIMIT_VELOCITY"] / 1000 == 2 * default["actuator.max_velocity_mm_s"]
    assert DEFAULT_PARAMS["LIMIT_ACCELERATION"] == default["limits.acceleration_mm_s2"]
    assert DEFAULT_PARAMS["HEARTBEAT_TIMEOUT"] == default["target.heartbeat_timeout_ms"]


def test_counters_read_every_page_of_the_dbc(channel):
    """Rig.counters() returns every RIG_COUNTERS signal of the DBC's pages, the
    worst lateness (page 4, 32 bits) included, and the play still works after it
    (the counters leave the filter again). A single-axis target sends no
    FAULTS_EXT page (2 axes or more), and the host does not wait for one."""
    tgt = FakeTarget(channel)
    names = [s.name for s in protocol.load_database().get_message_by_name("RIG_COUNTERS").signals
             if s.multiplexer_ids and s.name != "FAULTS_EXT"]
    assert protocol.counter_pages(2)[5] == ("FAULTS_EXT",)
    assert 5 not in protocol.counter_pages()
    tgt.counters = {n: 11 * (k + 1) for k, n in enumerate(names)}
    tgt.counters["WORST_LATENESS_US"] = 70_000  # more than 16 bits hold
    tgt.start()
    try:
        with _open(channel) as rig:
            got = rig.counters()
            assert got == tgt.counters
            assert {"LATE_TICKS", "WORST_LATENESS_US"} <= got.keys()
            u = np.linspace(0.0, 1.0, 100)
            np.testing.assert_allclose(rig.play(u), _expected(u), atol=0.006)
    finally:
        tgt.close()
    assert tgt.errors == []
