"""A small stand-in of ``rigtarget`` on python-can's ``virtual`` interface.

For host tests of the session layer without a bus (the back-to-back habit of
python-can: the same host code then runs against the real target over vcan in
tests/hil). It follows can_dbc/PROTOCOL.md for what the host sees: status
every 50 ms, parameter acks, ARM/START/STOP/RESET/ABORT, drive buffer and
free-run ticks, response frames with SEQ, CRC and counter. It *checks* every
host frame's CRC and alive counter the way the target does and records
errors in ``self.errors``, so the tests also prove the host's E2E protection.

It is an independent oracle of the host's protocol code: it reads
can_dbc/rig.dbc with cantools itself, computes the CRC with ``crccheck``'s
CRC-8/SAE-J1850 (not ilcrig's), and knows the numbers of the protocol from
the DBC or from PROTOCOL.md, not from ``ilcrig.protocol``. Its parameter
values are the built-in defaults, the linear rig's (``DEFAULT_PARAMS``; tests/host/test_session.py
checks them against ``build/rigsim --list-params``).

The plant is a first-order lag with one tick of delay:
``x[k] = x[k-1] + alpha * (u[k-1] - x[k-1])``, quantised to 0.01 mm. With
``load_cell_n_per_mm`` it has a load cell reading ``-k x`` (a spring), sent in
RIG_FORCE frames (4 N steps, the DBC's scale), one with each response frame
(before it, where rigtarget sends it after: the host must not rely on the
order) while STREAM_FORCE is 1; without it a STREAM_FORCE write of 1 answers UNSUPPORTED.

Injection (like ``rigtarget --inject``): ``drop``, ``dup``, ``swap``, ``stall``
at a response frame SEQ, ``fault`` (UNDERRUN) at a drive sample,
``drop_force`` at a force frame SEQ, and ``drop_ack``: the number of
parameter requests ignored before answering.
"""

from __future__ import annotations

import threading
import time
from pathlib import Path

import can
import cantools
from crccheck.crc import Crc8SaeJ1850

DBC = cantools.database.load_file(str(Path(__file__).resolve().parents[2] / "can_dbc" / "rig.dbc"))
#: Messages the target sends (the DBC's senders).
TARGET_TO_HOST = {m.name for m in DBC.messages if "RIGTARGET" in m.senders}
#: Parameter values of the default rig (hil/plants/linear.ini), in DBC raw units:
#: RATE_HZ Hz, KP/KI/KD/KFF 1e-9, LIMIT_STROKE / LIMIT_VELOCITY in um and um/s,
#: LIMIT_ACCELERATION mm/s^2, HEARTBEAT_TIMEOUT ms, BUFFER_CAPACITY samples.
DEFAULT_PARAMS = {
    "RATE_HZ": 1000,
    "KP": 2_800_000,
    "KI": 0,
    "KD": 0,
    "KFF": 570_000_000,
    "LIMIT_STROKE": 250_000,
    "LIMIT_VELOCITY": 9_000_000,  # twice the 4500 mm/s full-spool velocity
    "LIMIT_ACCELERATION": 10_000_000,
    "HEARTBEAT_TIMEOUT": 100,
    "STREAM_VALVE": 0,
    "STREAM_FORCE": 0,
    "LIMIT_WARP": 0,
    "STREAM_ACCEL": 0,
    "HARD_STROKE": 1_000_000,
    "HARD_VELOCITY": 10_000_000,
    "HARD_VALVE": 1_000_000_000,
    "BUFFER_CAPACITY": 2048,
    "PROTOCOL_VERSION": int(DBC.version.rsplit("-", 1)[1]),  # VERSION "ilcrig-rig-N"
    "AXES": 1,
}
#: RIG_COUNTERS' pages (its multiplexer) a single-axis target sends: page ->
#: signal names; FAULTS_EXT's page is a target of 2 axes or more's (PROTOCOL.md).
COUNTER_PAGES: dict[int, list[str]] = {}
for _s in DBC.get_message_by_name("RIG_COUNTERS").signals:
    for _p in _s.multiplexer_ids or ():
        COUNTER_PAGES.setdefault(_p, []).append(_s.name)
COUNTER_PAGES = {p: n for p, n in COUNTER_PAGES.items() if "FAULTS_EXT" not in n}


def frame_crc(frame_id: int, data: bytes) -> int:
    """PROTOCOL.md's E2E CRC: CRC-8/SAE-J1850 over the id (2 bytes BE) and bytes 1.."""
    return Crc8SaeJ1850.calc(bytes([(frame_id >> 8) & 0x07, frame_id & 0xFF]) + bytes(data[1:]))


class FakeTarget(threading.Thread):
    def __init__(self, channel: str, *, node: int = 1, capacity: int = 2048,
                 rate_hz: int = 1000, alpha: float = 0.3, inject: dict | None = None,
                 load_cell_n_per_mm: float | None = None):
        super().__init__(daemon=True)
        self.bus = can.Bus(interface="virtual", channel=channel)
        self.db = DBC
        self.off = node - 1
        self.by_id = {m.frame_id + self.off: m for m in self.db.messages}
        self.msg = {m.name: m for m in self.db.messages}
        self.capacity, self.rate_hz, self.alpha = capacity, rate_hz, alpha
        self.load_cell = load_cell_n_per_mm
        self.force_frames = 0
        self.inject = dict(inject or {})
        self.errors: list[str] = []
        req = self.db.get_message_by_name("RIG_PARAM_REQUEST")
        self.param_ids = {s.name: s.multiplexer_ids[0] for s in req.signals if s.multiplexer_ids}
        self.params = {self.param_ids[k]: v for k, v in DEFAULT_PARAMS.items()}
        self.params[self.param_ids["RATE_HZ"]] = rate_hz
        self.params[self.param_ids["BUFFER_CAPACITY"]] = capacity
        self.state, self.faults = 0, 0
        self.last_ctr: dict[int, int | None] = {}
        self.tx_ctr: dict[str, int] = {}
        self.heartbeats = 0
        #: What RIG_COUNTERS carries (raw values; absent names are 0).
        self.counters: dict[str, int] = {}
        self.stop_evt = threading.Event()
        self._reset_drive()

    # frames -------------------------------------------------------------
    def send(self, name, signals):
        m = self.msg[name]
        c = (self.tx_ctr.get(name, -1) + 1) & 15
        self.tx_ctr[name] = c
        data = bytearray(m.encode({"CRC": 0, "COUNTER": c, **signals}, scaling=False,
                                  strict=False))
        fid = m.frame_id + self.off
        data[0] = frame_crc(fid, data)
        self.bus.send(can.Message(arbitration_id=fid, data=bytes(data), is_extended_id=False))

    def _reset_drive(self):
        self.buf: list[int] = []
        self.expected_seq = 0
        self.n = 0
        self.tick = 0
        self.x = 0.0
        self.u_prev = 0.0
        self.out: list[int] = []
        self.out_force: list[int] = []
        self.resp_seq = 0
        self.held = None

    def _check_e2e(self, m, msg, sig) -> bool:
        if frame_crc(msg.arbitration_id, msg.data) != msg.data[0]:
            self.errors.append(f"bad CRC on {m.name}")
            return False
        resync = m.name == "RIG_COMMAND" and sig["CODE"] in (1, 6)
        last = self.last_ctr.get(msg.arbitration_id)
        ok = resync or last is None or sig["COUNTER"] == (last + 1) & 15
        if not ok:
            self.errors.append(f"bad counter on {m.name}: {sig['COUNTER']} after {last}")
            return False
        if resync:
            self.last_ctr = {k: None for k in self.last_ctr}
        self.last_ctr[msg.arbitration_id] = sig["COUNTER"]
        return True

    def _handle(self, msg):
        m = self.by_id.get(msg.arbitration_id)
        if m is None or m.name in TARGET_TO_HOST:
            return
        sig = m.decode(bytes(msg.data), decode_choices=False, scaling=False)
        if not self._check_e2e(m, msg, sig):
            return
        if m.name == "RIG_HEARTBEAT":
            self.heartbeats += 1
        elif m.name == "RIG_COMMAND":
            code = sig["CODE"]
            if code == 1 and self.state in (0, 1):
                self.state = 1
                self._reset_drive()
            elif code == 3 and self.state == 1:
                self.state, self.n = 2, sig["DRIVE_LENGTH"]
            elif code == 4 and not self.inject.get("ignore_stop"):  # a target gone deaf
                self.state = {1: 0, 2: 3, 3: 0}.get(self.state, self.state)
            elif code == 6 and self.state in (1, 3, 4):
                self.state, self.faults = 0, 0
        elif m.name == "RIG_PARAM_REQUEST":
            if self.inject.get("drop_ack", 0) > 0:  # a request lost on the way
                self.inject["drop_ack"] -= 1
                return
            pid = sig["PARAM_ID"]
            name = next(s.name for s in m.signals if s.multiplexer_ids and
                        pid in s.multiplexer_ids)
            result = 0
            axis = sig["AXIS"]
            if axis >= 1:  # one axis: AXIS 0 only, per-axis parameter or not
                result = 7  # BAD_AXIS
            elif name in ("LIMIT_WARP", "STREAM_ACCEL") and sig["OP"] == 1 and sig[name] != 0:
                result = 5  # UNSUPPORTED on one axis
            elif name == "STREAM_FORCE" and sig["OP"] == 1 and sig[name] == 1 \
                    and self.load_cell is None:
                result = 5  # UNSUPPORTED (PROTOCOL.md: no load cell)
            elif sig["OP"] == 1:
                self.params[pid] = sig[name]
            value = 0 if result == 7 else self.params.get(pid, 0)
            self.send("RIG_PARAM_ACK", {"OP": sig["OP"], "PARAM_ID": pid, "AXIS": axis,
                                        name: value, "RESULT": result})
        elif m.name == "RIG_DRIVE" and self.state in (1, 2):
            if sig["SEQ"] != self.expected_seq:
                self.errors.append(f"drive SEQ {sig['SEQ']} != {self.expected_seq}")
                self._fault(5)
                return
            self.expected_seq += 1
            self.buf += [sig["SAMPLE0"], sig["SAMPLE1"]]
            if len(self.buf) > self.capacity:
                self.errors.append("buffer overflow")
                self._fault(7)

    def _fault(self, bit):
        self.state = 4
        self.faults |= 1 << bit

    def _run_ticks(self):
        while self.state == 2 and self.buf and self.tick < self.n:
            if "stall" in self.inject and self.resp_seq >= self.inject["stall"]:
                return
            if "fault" in self.inject and self.tick >= self.inject["fault"]:
                self._fault(0)
                return
            u = self.buf.pop(0) / 100.0
            self.x += self.alpha * (self.u_prev - self.x)
            self.u_prev = u
            self.out.append(int(round(self.x * 100)))
            self.out_force.append(int(round(-(self.load_cell or 0.0) * self.x / 4.0)))
            self.tick += 1
            if len(self.out) == 2 or self.tick == self.n:
                if len(self.out) == 1:
                    self.out.append(self.out[0])
                    self.out_force.append(self.out_force[0])
                self._respond(self.out, self.out_force)
                self.out, self.out_force = [], []
        if self.state == 2 and self.tick >= self.n:
            self.state = 3

    def _respond(self, pos, force):
        seq = self.resp_seq
        self.resp_seq += 1
        frame = {"SEQ": seq, "POSITION0": pos[0], "POSITION1": pos[1]}
        if self.params[self.param_ids["STREAM_FORCE"]] == 1 and self.inject.get("drop_force") != seq:
            self.force_frames += 1
            self.send("RIG_FORCE", {"SEQ": seq, "FORCE0": force[0], "FORCE1": force[1]})
        if self.inject.get("drop") == seq:
            return
        if self.inject.get("swap") == seq:
            self.held = frame
            return
        self.send("RIG_RESPONSE", frame)
        if self.held is not None:
            self.send("RIG_RESPONSE", self.held)
            self.held = None
        if self.inject.get("dup") == seq:
            self.send("RIG_RESPONSE", frame)

    def run(self):
        next_status = 0.0
        while not self.stop_evt.is_set():
            msg = self.bus.recv(timeout=0.005)
            while msg is not None:
                self._handle(msg)
                msg = self.bus.recv(timeout=0)
            self._run_ticks()
            now = time.monotonic()
            if now >= next_status:
                next_status = now + 0.05
                self.send("RIG_STATUS", {"STATE": self.state, "FAULTS": self.faults,
                                         "FREE_SAMPLES": max(0, self.capacity - len(self.buf)),
                                         "RAMPING": 0, "FAULT_AXIS": 0,
                                         "TICK": self.tick & 0xFFFFFF})
                for page, names in sorted(COUNTER_PAGES.items()):
                    self.send("RIG_COUNTERS", {"PAGE": page,
                                               **{n: self.counters.get(n, 0) for n in names}})

    def close(self):
        self.stop_evt.set()
        self.join(2)
        self.bus.shutdown()
