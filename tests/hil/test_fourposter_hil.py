"""The four-poster over vcan (issue 18): ``build/rigtarget --free-run`` on
hil/plants/four-poster.ini (four linear.ini platens under the host's mid-size
car, 500 Hz, node 4), the host's CLI in-process as a user runs it.

* ``ilcrig identify --axes 4 --measure accel`` (the built-in orthogonal
  multisines, a 4 s period) and ``ilcrig correct`` of the road load data's
  spindle accelerations (``ilcrig._fourposter.targets``: the host's road under
  the host's car, 10 s), 3 model iterations and up to 3 rig iterations: every
  spindle channel at 99 % or more by rig 3.
* A fault on one axis mid-play (axis 2's drive stream skips a frame): the
  target faults with DRIVE_SEQUENCE naming axis 2, and all four platens ramp
  to a hold together (per-axis deceleration limits make the ramp 0.1 s long):
  each platen's stopping distance is its speed times one common time, and
  they come to rest within 40 ms of each other (their position loops' lag).
"""

from __future__ import annotations

import json
import time
from pathlib import Path

import numpy as np
import pytest

from ilcrig import _fourposter, cli, io, targets

from rig_host import STATES, Host

ROOT = Path(__file__).resolve().parents[2]
PLANT = ROOT / "hil" / "plants" / "four-poster.ini"
NODE = 4
RATE_HZ = 500.0
BUS = ["--interface", "socketcan", "--channel", "vcan0", "--node", str(NODE)]


@pytest.fixture(scope="module")
def four_poster(vcan):
    t = targets.TargetProcess(vcan[0], node=NODE, plant=PLANT)
    assert "axes=4" in t.ready_line, t.ready_line
    yield t
    t.stop()


def test_identify_and_correct_the_road_load_data_on_the_four_poster(four_poster, tmp_path):
    model = tmp_path / "model.json"
    t0 = time.monotonic()
    rc = cli.main(["identify", "--axes", "4", "--measure", "accel", "--period", "4", *BUS,
                   "-o", str(model)])
    assert rc == 0 and model.is_file()
    rec = json.loads(model.read_text())
    assert rec["outputs"] == [f"axis{a}_m/s2" for a in range(1, 5)]
    t_id = time.monotonic() - t0

    road = _fourposter.targets(RATE_HZ, 10.0)["road"]  # (n, 4) spindle accelerations, m/s^2
    ref = tmp_path / "road.csv"
    io.write_channels(ref, [io.Channel(road[:, a], RATE_HZ, f"axis{a + 1}", "m/s2")
                            for a in range(4)])
    drive, summary = tmp_path / "drive.csv", tmp_path / "summary.json"
    t0 = time.monotonic()
    rc = cli.main(["correct", str(ref), "--model", str(model), *BUS, "--iterations", "3",
                   "--target-fit", "99", "-o", str(drive), "--summary", str(summary)])
    assert rc == 0 and drive.is_file()
    s = json.loads(summary.read_text())
    rig = [it for it in s["iterations"] if it["source"] == "rig"]
    assert [it["index"] for it in rig][:1] == [0]
    names = [f"axis{a}_m/s2" for a in range(1, 5)]
    for it in rig:
        print(f"four-poster road, rig {it['index']}: "
              + " ".join(f"{n} {it['fits'][n]:7.3f}" for n in names))
    best = {n: max(it["fits"][n] for it in rig[:4]) for n in names}
    worst_play = max(min(it["fits"][n] for n in names) for it in rig[:4])
    print(f"identify {t_id:.0f} s, correct {time.monotonic() - t0:.0f} s; by rig 3 the best "
          f"play's worst channel {worst_play:.3f} %")
    assert worst_play >= 99.0, best


def _play_to_a_fault(host: Host, n: int) -> None:
    """ARM, preload n samples of every axis's moving drive, START, wait until the
    target has played them all (every axis's last response frame is in), then
    send axis 2's next drive frame one SEQ ahead (a lost frame): the fault comes
    at tick n, while every axis moves."""
    v_per_sample = (0.02, 0.01, -0.01, 0.01)  # mm a sample: 10 / 5 / -5 / 5 mm/s
    host.command("ARM")
    host.wait_state("ARMED")
    for seq in range(n // 2):
        for a in range(4):
            x = (2 * seq * v_per_sample[a], (2 * seq + 1) * v_per_sample[a])
            host.send(host.axis_message("RIG_DRIVE", a + 1), SEQ=seq, SAMPLE0=x[0], SAMPLE1=x[1])
        if seq % 64 == 63:
            time.sleep(0.005)  # the VM's vcan queue
    host.command("START", n + 1000)
    deadline = time.monotonic() + 8
    while not all(n // 2 - 1 in host.streams.get(host.axis_message("RIG_RESPONSE", a + 1), {})
                  for a in range(4)):
        assert time.monotonic() < deadline, "the preloaded drive did not play"
        time.sleep(0.01)
    host.send("RIG_DRIVE_2", SEQ=n // 2 + 1, SAMPLE0=0.0, SAMPLE1=0.0)


def test_a_fault_on_one_axis_ramps_all_four_to_a_hold_together(four_poster):
    host = Host("vcan0", node=NODE, axes=4)
    try:
        host.start_heartbeat()
        host.command("RESET")  # a new session: RESET resynchronises every counter (PROTOCOL.md)
        host.wait_state("IDLE")
        # the play holds its stream until the preload has played: a free-run target
        # takes an empty buffer for an underrun after max(2 s, the heartbeat timeout)
        assert host.param("WRITE", "HEARTBEAT_TIMEOUT", 10_000)["RESULT"] == 0
        for a, accel in enumerate((100, 400, 250, 1000)):  # mm/s^2: axis 1 leads, T = 0.1 s
            ack = host.param("WRITE", "LIMIT_ACCELERATION", accel, axis=a + 1)
            assert ack["RESULT"] == 0 and ack["AXIS"] == a, ack
        fault = 1400  # the fault at tick 1400, 2.8 s into the play
        _play_to_a_fault(host, fault)
        st = host.wait_status(lambda d: STATES[d["STATE"]] == "FAULT" and not d["RAMPING"],
                              timeout=60)
        assert st["FAULTS"] == 1 << 5 and st["FAULT_AXIS"] == 2, st  # DRIVE_SEQUENCE, axis 2
        time.sleep(0.3)
        pos = [host.stream_samples(host.axis_message("RIG_RESPONSE", a + 1)) for a in range(4)]
        m = min(len(p) for p in pos)
        pos = np.array([p[:m] for p in pos]).T  # (ticks, 4), mm
        assert m >= fault + 100, m  # the drive up to the fault, the ramp (0.1 s) and its 0.1 s hold
        # before the fault every platen moves at its own velocity
        v = (pos[fault - 20] - pos[fault - 120]) / 100
        np.testing.assert_allclose(v, (0.02, 0.01, -0.01, 0.01), atol=0.002)
        # each platen's speed (over 20 ms) from its own before the fault to a hold:
        # the tick from which it stays below a fifth of it, after the ramp's 50
        v0 = np.array((0.02, 0.01, -0.01, 0.01))
        speed = np.abs(pos[10:] - pos[:-10]) / 10  # mm a sample, centred 5 ticks later
        slow = speed[fault - 5:] < 0.2 * np.abs(v0)
        stop = [fault + int(np.max(np.nonzero(~slow[:, a])[0], initial=-1)) + 1 for a in range(4)]
        dist = pos[-1] - pos[fault]
        print(f"fault at tick {fault}; each platen below a fifth of its speed from ticks {stop}; "
              f"stopping distances {np.round(dist, 3)} mm (references: 0.5 0.25 -0.25 0.25); "
              f"speeds at the end {np.round(speed[-1] / np.abs(v0), 2)} of their own")
        # the references stop in one tick (test_target_axes); the platens follow
        # through their position loops (about 80 ms), so within 40 ms of each other
        assert max(stop) - min(stop) <= 20, stop
        assert min(stop) > fault + 25, stop  # a ramp of 0.1 s, not a jump
        assert max(stop) < len(pos) - 10, stop  # and held to the end
        # time-scaled: every axis stops over the same time, so its stopping distance
        # is its own speed times one common time (alone, each at its own deceleration
        # limit, they would be 0.5 / 0.031 / -0.05 / 0.0125 mm)
        t_stop = dist / v0
        print(f"stopping distance / speed: {np.round(t_stop, 1)} ticks")
        assert np.ptp(t_stop) < 0.1 * np.mean(t_stop), t_stop
        assert 25 < np.mean(t_stop) < 60, t_stop
        host.command("RESET")
        host.wait_state("IDLE")
    finally:
        host.param("WRITE", "HEARTBEAT_TIMEOUT", 100)
        for a in range(4):
            host.param("WRITE", "LIMIT_ACCELERATION", 10_000_000, axis=a + 1)
        host.close()
