"""HIL tests of build/rigtarget over vcan, with python-can + cantools + can_dbc/rig.dbc only.

Run under hil/with-vcan. The target runs in free-run mode and the heartbeat
timeout is raised (ILCRIG_HIL_HEARTBEAT_MS, default 1500 ms) because Python in
the VM is about 20x slower.
"""

import io
import json
import math
import os
import re
import signal
import subprocess
import sys
import time

import cantools
import pytest

from rig_host import (DBC_PATH, REPO, STATES, Host, Target, encode, env_timeout_ms, fit,
                      node_id)

CAP = 2048


def plant(timeout_ms=None):
    return f"target.heartbeat_timeout_ms = {timeout_ms or env_timeout_ms()}\n"


def sine(n, amp=5.0, hz=1.0, rate=1000):
    return [round(amp * math.sin(2 * math.pi * hz * k / rate), 2) for k in range(n)]


@pytest.fixture
def session(vcan, tmp_path):
    made = []

    def make(node=1, channel=None, **kw):
        t = Target(channel or vcan[0], node=node, plant_text=kw.pop("plant_text", plant()),
                   tmp_path=tmp_path, **kw)
        h = Host(channel or vcan[0], node=node)
        made.append((t, h))
        return t, h

    yield make
    for t, h in made:
        h.close()
        t.stop()


def test_sine_is_tracked_and_matches_rigsim(session, tmp_path):
    t, h = session()
    h.start_heartbeat()
    h.command("RESET")
    drive = sine(3000)
    pos = h.play(drive)
    assert len(pos) == len(drive)
    f = fit(drive, pos)
    print(f"HIL sine 1 Hz 5 mm, 3000 samples: fit {f:.2f} %")
    assert f > 90.0
    with h.lock:
        order = list(h.response_order)
    assert order == list(range(1500)), "response SEQ lost, duplicated or reordered"
    # the same drive through rigsim (the core without a bus) gives the same samples
    csv = tmp_path / "drive.csv"
    csv.write_text("time_s,drive_mm\n" + "".join(f"{k / 1000},{v}\n" for k, v in enumerate(drive)))
    plantf = tmp_path / "plant-node1.ini"
    out = subprocess.run([str(REPO / "build" / "rigsim"), "--plant", str(plantf)],
                         stdin=open(csv), capture_output=True, text=True, check=True).stdout
    sim = [float(line.split(",")[1]) for line in out.split()[1:]]
    assert max(abs(a - b) for a, b in zip(sim, pos)) <= 0.0051
    st = h.wait_state("DONE")
    assert st["TICK"] == 3000 and st["FAULTS"] == 0
    c = h.fresh_counts()
    assert c["UNDERRUNS"] == 0 and c["SEQ_ERRORS"] == 0 and c["CRC_ERRORS"] == 0
    h.command("STOP")
    h.wait_state("IDLE")
    assert t.stop() == 0


def test_kill_streamer_mid_drive_ramps_and_faults(session, tmp_path, vcan):
    t, h = session(free_run=False)  # real time: the drive outlasts the streamer
    limit = h.param("READ", "LIMIT_VELOCITY")["LIMIT_VELOCITY"]
    n = 20000
    drive = sine(n, amp=20.0, hz=2.0)  # 251 mm/s peak
    pairs = [(drive[i], drive[i + 1]) for i in range(0, n, 2)]
    cfg = {
        "channel": vcan[0],
        "hb": [[m.arbitration_id, bytes(m.data).hex()] for m in
               (encode("RIG_HEARTBEAT", 1, c) for c in range(16))],
        "arm": [node_id("RIG_COMMAND", 1), bytes(encode("RIG_COMMAND", 1, 0, CODE=1).data).hex()],
        "start": [node_id("RIG_COMMAND", 1),
                  bytes(encode("RIG_COMMAND", 1, 1, CODE=3, DRIVE_LENGTH=n).data).hex()],
        "drive": [[node_id("RIG_DRIVE", 1),
                   bytes(encode("RIG_DRIVE", 1, k, SEQ=k, SAMPLE0=a, SAMPLE1=b).data).hex()]
                  for k, (a, b) in enumerate(pairs)],
        "resp_id": node_id("RIG_RESPONSE", 1),
        "capacity": CAP - 64,
    }
    cj = tmp_path / "stream.json"
    cj.write_text(json.dumps(cfg))
    child = subprocess.Popen([sys.executable, str(REPO / "tests" / "hil" / "_kill_streamer.py"), str(cj)],
                             stdout=subprocess.PIPE, text=True)
    try:
        assert child.stdout.readline().strip() == "streaming"
        h.wait_status(lambda d: STATES[d["STATE"]] == "RUNNING" and d["TICK"] > 2500, timeout=60)
    finally:
        child.kill()  # SIGKILL: no goodbye, the heartbeat just stops
        child.wait()
    st = h.wait_state("FAULT", timeout=30)
    assert st["FAULTS"] & 0b11, f"expected heartbeat/underrun fault, got {st['FAULTS']:#x}"
    st = h.wait_status(lambda d: d["RAMPING"] == 0 and STATES[d["STATE"]] == "FAULT", timeout=30)
    time.sleep(0.3)
    with h.lock:
        seqs = sorted(h.responses)
        pos = [p for s in seqs for p in h.responses[s]]
    assert seqs == list(range(len(seqs)))
    vel = [abs(b - a) * 1000.0 for a, b in zip(pos, pos[1:])]
    ramp = pos[st["TICK"] - 400 if st["TICK"] > 400 else 0:]
    print(f"kill mid-drive: fault {st['FAULTS']:#x} at tick {st['TICK']}, max |v| {max(vel):.0f} mm/s "
          f"(limit {limit:.0f}), hold at {pos[-1]:.2f} mm")
    assert max(vel) <= limit
    # Settling at the hold: the ramp stops the reference (at the default 1e7 mm/s^2
    # almost at once) and holds it RIG_TARGET_SETTLE_MS (100 ms); the actuator
    # follows through its position loop, which on the built-in rig (linear.ini's, the paper's,
    # a closed-loop pole near 4 Hz) keeps about 10 % of the velocity it had at
    # the stop after those 100 ms. So: at most a quarter of the ramp's peak
    # velocity left, or one wire step (0.01 mm) a tick.
    v_end = abs(ramp[-1] - ramp[-2]) * 1000.0
    v_ramp = max(abs(b - a) * 1000.0 for a, b in zip(ramp, ramp[1:]))
    assert v_end <= max(0.25 * v_ramp, 10.0 + 1e-6), (v_end, v_ramp)
    c = h.fresh_counts()
    assert c["UNDERRUNS"] + (st["FAULTS"] & 2) >= 1
    h.command("RESET")
    h.wait_state("IDLE")
    assert t.stop() == 0


def test_malformed_frames_are_counted_and_nothing_moves(session):
    t, h = session()
    h.start_heartbeat()
    h.command("RESET")
    h.command("ARM")
    empty = h.wait_state("ARMED")["FREE_SAMPLES"]
    for k in range(10):
        h.send("RIG_DRIVE", SEQ=k, SAMPLE0=1.0, SAMPLE1=1.0)
    # The baseline must be a status sent after the target took all ten frames;
    # the first ARMED status after sending may predate the last few of them.
    before_st = h.wait_status(
        lambda d: STATES[d["STATE"]] == "ARMED" and d["FREE_SAMPLES"] == empty - 20)
    before = h.fresh_counts()
    with h.lock:
        n_resp = len(h.responses)
    node = 1
    # bad CRC
    m = encode("RIG_DRIVE", node, h.counters["RIG_DRIVE"], SEQ=10, SAMPLE0=50.0, SAMPLE1=50.0)
    m.data[0] ^= 0xFF
    h.bus.send(m)
    # bad counter: a repeat of the last drive counter (frame 9 again)
    h.bus.send(encode("RIG_DRIVE", node, 9, SEQ=9, SAMPLE0=50.0, SAMPLE1=50.0))
    # wrong DLC: a heartbeat with 8 bytes, a START command cut to 5 bytes
    hb = encode("RIG_HEARTBEAT", node, 0)
    hb.data = bytes(hb.data) + bytes(6)
    hb.dlc = 8
    h.bus.send(hb)
    st = encode("RIG_COMMAND", node, h.counters["RIG_COMMAND"], CODE=3, DRIVE_LENGTH=20)
    st.data = bytes(st.data[:5])
    st.dlc = 5
    h.bus.send(st)
    # unknown id in the node's slot
    import can
    h.bus.send(can.Message(arbitration_id=0x1E1, data=bytes(8), is_extended_id=False))
    time.sleep(0.5)
    after = h.fresh_counts()
    st2 = h.wait_state("ARMED")
    delta = {k: (after[k] - before[k]) % 65536 for k in after}
    print("malformed counters delta:", {k: v for k, v in delta.items() if v})
    assert delta["CRC_ERRORS"] == 1
    assert delta["COUNTER_ERRORS"] == 1
    assert delta["DLC_ERRORS"] == 2
    assert delta["UNKNOWN_IDS"] == 1
    assert st2["FREE_SAMPLES"] == before_st["FREE_SAMPLES"]
    assert st2["TICK"] == before_st["TICK"] and st2["FAULTS"] == 0
    with h.lock:
        assert len(h.responses) == n_resp  # nothing moved
    assert t.stop() == 0


def test_frames_the_kernel_drops_at_the_targets_queue_are_counted(session, vcan):
    """A stopped target's receive queue overflows; the kernel's count of the frames
    it dropped there (the socket's SO_MEMINFO) is in the target's stop line."""
    import socket
    import struct

    t, h = session()
    os.kill(t.proc.pid, signal.SIGSTOP)
    try:
        # unknown ids in node 1's slot (ignored and counted): more than the
        # target's 4 MiB (8 MiB granted) receive queue holds at about 1 kB a frame
        frame = struct.pack("=IB3x8s", 0x1E1, 8, bytes(8))
        with socket.socket(socket.AF_CAN, socket.SOCK_RAW, socket.CAN_RAW) as s:
            s.bind((vcan[0],))
            for _ in range(30000):
                s.send(frame)
    finally:
        os.kill(t.proc.pid, signal.SIGCONT)
    # The target still answers once it has read its queue: a parameter read is
    # answered only after every frame queued before the request; one sent while
    # the queue is still full is dropped too, so it is asked again.
    for attempt in range(5):
        try:
            assert h.param("READ", "RATE_HZ", timeout=3.0)["RATE_HZ"] == 1000
            break
        except AssertionError:
            if attempt == 4:
                raise
    assert t.stop() == 0
    m = re.search(r"rx dropped by the kernel (\d+)\)", t.proc_stderr)
    assert m, t.proc_stderr
    assert int(m.group(1)) > 0, t.proc_stderr


def test_two_targets_on_one_bus(session):
    t1, h1 = session(node=1)
    t2, h2 = session(node=2)
    for h in (h1, h2):
        h.start_heartbeat()
        h.command("RESET")
    d1, d2 = sine(1000, amp=3.0), sine(1000, amp=-6.0)
    p1 = h1.play(d1)
    p2 = h2.play(d2)
    f1, f2 = fit(d1, p1), fit(d2, p2)
    print(f"two targets: node 1 fit {f1:.1f} %, node 2 fit {f2:.1f} %")
    assert f1 > 80 and f2 > 80
    assert min(p2) < -4 and max(p1) < 4
    assert t1.stop() == 0 and t2.stop() == 0


def test_sigterm_mid_drive_ramps_then_exits(session):
    t, h = session(free_run=False)
    h.start_heartbeat()
    h.command("RESET")
    h.command("ARM")
    h.wait_state("ARMED")
    for k in range(1000):
        h.send("RIG_DRIVE", SEQ=k, SAMPLE0=10 * math.sin(k * 0.012), SAMPLE1=10 * math.sin(k * 0.012 + 0.006))
    h.command("START", 2000)
    h.wait_status(lambda d: d["TICK"] > 300)
    rc = t.stop(signal.SIGTERM)
    assert rc == 0
    st = h.wait_status(lambda d: STATES[d["STATE"]] == "FAULT", fresh=False, timeout=5)
    assert st["FAULTS"] & 0x04  # SHUTDOWN


def test_candump_log_decodes_with_cantools(session, tmp_path, vcan):
    log = tmp_path / "session.log"
    dump = subprocess.Popen(["candump", "-L", vcan[0]], stdout=open(log, "w"))
    time.sleep(0.3)
    try:
        t, h = session()
        h.start_heartbeat()
        h.command("RESET")
        h.param("READ", "BUFFER_CAPACITY")
        h.play(sine(200))
        h.command("STOP")
        time.sleep(0.3)
    finally:
        dump.send_signal(signal.SIGINT)
        dump.wait()
    text = log.read_text()
    lines = text.splitlines()
    assert len(lines) > 100
    # cantools' own log reader and decoder, in-process: the `cantools decode`
    # command is the same two calls, but its start-up imports matplotlib,
    # about a minute in the VM (tests/host/test_session.py runs the command).
    db = cantools.database.load_file(str(DBC_PATH))
    seen: set[str] = set()
    n = 0
    for line, frame in cantools.logreader.Parser(io.StringIO(text)).iterlines(
            keep_unknowns=True):
        assert frame is not None, f"cantools cannot parse log line {line!r}"
        msg = db.get_message_by_frame_id(frame.frame_id)  # KeyError: unknown id
        msg.decode(frame.data)  # strict: DLC and ranges as in the DBC
        seen.add(msg.name)
        n += 1
    assert n == len(lines)
    assert seen >= {"RIG_COMMAND", "RIG_HEARTBEAT", "RIG_DRIVE", "RIG_RESPONSE", "RIG_STATUS",
                    "RIG_COUNTERS", "RIG_PARAM_REQUEST", "RIG_PARAM_ACK"}, seen


def test_bad_plant_file_exits_2_naming_key_and_line(tmp_path, vcan):
    p = tmp_path / "bad.ini"
    p.write_text("rate_hz = 1000\ncontroller.kp = banana\n")
    r = subprocess.run([str(REPO / "build" / "rigtarget"), "--channel", vcan[0], "--plant", str(p)],
                       capture_output=True, text=True, timeout=30)
    assert r.returncode == 2
    assert "controller.kp" in r.stderr and ":2" in r.stderr


def test_realtime_without_the_right_to_sched_fifo_warns_once_and_runs(vcan, tmp_path):
    """Real-time mode asks for SCHED_FIFO 80 by default. The VM's guest is root, so
    the right is dropped for the test (setpriv takes CAP_SYS_NICE out of the
    bounding set; root's RLIMIT_RTPRIO is 0): one warning, normal scheduling, and
    the target still plays a drive in real time (preloaded: 1000 samples, 1 s).
    The exit line's late ticks and worst lateness are the ones RIG_COUNTERS sent."""
    t = Target(vcan[0], node=7, free_run=False, plant_text=plant(), tmp_path=tmp_path,
               wrapper=["setpriv", "--bounding-set", "-sys_nice", "--inh-caps", "-sys_nice"])
    h = Host(vcan[0], node=7)
    try:
        assert "mode=real-time sched=normal:0" in t.ready, t.ready
        h.start_heartbeat()
        h.command("RESET")
        drive = sine(1000, amp=2.0)
        pos = h.play(drive)
        assert len(pos) == len(drive) and fit(drive, pos) > 80.0
        counts = h.fresh_counts()  # DONE: no tick runs after the play
    finally:
        h.close()
        assert t.stop() == 0
    err = t.proc_stderr
    assert err.count("SCHED_FIFO priority 80 not permitted") == 1, err
    assert "running with normal scheduling" in err
    m = re.search(r"stopped \(faults 0x\w+, late ticks (\d+), worst lateness (\d+) us", err)
    assert m, err
    # the exit line and RIG_COUNTERS (page 2 LATE_TICKS, page 4 WORST_LATENESS_US) agree
    assert int(m.group(1)) == counts["LATE_TICKS"], (err, counts)
    assert int(m.group(2)) == counts["WORST_LATENESS_US"], (err, counts)


def test_realtime_steps_not_permitted_share_one_warning_line(vcan, tmp_path):
    """Two steps refused at once (SCHED_FIFO without CAP_SYS_NICE, mlockall
    without CAP_IPC_LOCK under a memlock limit of 0): one warning line names
    both, and the target runs with normal scheduling and pageable memory."""
    t = Target(vcan[0], node=10, free_run=False, plant_text=plant(), tmp_path=tmp_path,
               wrapper=["prlimit", "--memlock=0", "setpriv", "--bounding-set",
                        "-sys_nice,-ipc_lock", "--inh-caps", "-sys_nice,-ipc_lock"])
    try:
        assert "mode=real-time sched=normal:0 mem=pageable" in t.ready, t.ready
    finally:
        assert t.stop() == 0
    warnings = [ln for ln in t.proc_stderr.splitlines() if "warning" in ln]
    assert len(warnings) == 1, t.proc_stderr
    assert "cannot lock memory (mlockall:" in warnings[0], warnings
    assert "SCHED_FIFO priority 80 not permitted" in warnings[0], warnings
    assert "CAP_IPC_LOCK" in warnings[0] and "CAP_SYS_NICE" in warnings[0], warnings


@pytest.mark.parametrize("priority, sched", [("60", "fifo:60"), ("0", "normal:0")])
def test_realtime_priority_as_asked(vcan, tmp_path, priority, sched):
    """--rt-priority N runs SCHED_FIFO N (root has the right); 0 asks for normal
    scheduling and is no failure: no warning at all (nor the idle-state hold,
    which comes with a SCHED_FIFO request only)."""
    t = Target(vcan[0], node=9, free_run=False, plant_text=plant(), tmp_path=tmp_path,
               extra=["--rt-priority", priority])
    try:
        assert f"mode=real-time sched={sched} mem=locked" in t.ready, t.ready
        if priority == "0":
            assert "idle=any" in t.ready, t.ready
    finally:
        assert t.stop() == 0
    if priority == "0":
        assert "warning" not in t.proc_stderr, t.proc_stderr


def test_realtime_with_the_right_runs_sched_fifo(vcan, tmp_path):
    """As root (CAP_SYS_NICE) the loop runs SCHED_FIFO 80 with memory locked, and
    with write access to /dev/cpu_dma_latency (root has it; a user needs a udev
    rule) the CPUs are held out of deep idle states; without it, one warning
    says so and the ready line says idle=any."""
    can_hold = os.access("/dev/cpu_dma_latency", os.W_OK)
    t = Target(vcan[0], node=8, free_run=False, plant_text=plant(), tmp_path=tmp_path,
               extra=["--cpu", "0"])
    try:
        idle = "shallow" if can_hold else "any"
        assert f"mode=real-time sched=fifo:80 mem=locked idle={idle}" in t.ready, t.ready
        # worst-case bus load at 1 kHz, 1 Mbit/s: drive and response streams,
        # status, counters and heartbeat (can_dbc/PROTOCOL.md, "Bus load")
        assert t.ready.split()[-1] == "busload=15.5%", t.ready
    finally:
        assert t.stop() == 0
    warnings = [ln for ln in t.proc_stderr.splitlines() if "warning" in ln]
    if can_hold:
        assert warnings == [], t.proc_stderr
    else:
        assert len(warnings) == 1 and "/dev/cpu_dma_latency" in warnings[0], t.proc_stderr
