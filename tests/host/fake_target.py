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

**N axes** (``axes=N``, 1..4; default 1, the single-axis target above
exactly): AXES reads N; the parameters PROTOCOL.md's table marks *per axis*
(read from that table, :data:`PER_AXIS`) have a value per axis, and an AXIS
>= N, or a shared parameter with AXIS != 0, answers BAD_AXIS. Each axis has
its own drive stream (``RIG_DRIVE``, ``RIG_DRIVE_2`` ...: SEQ and alive
counter checked per stream; another axis's drive is an error) and buffer, its
own lag (the same ``alpha``, uncoupled), and its own ``RIG_RESPONSE_a``, sent
axis 1 first. With STREAM_ACCEL = 1 (N >= 2 and ``sensors``; else
UNSUPPORTED) every axis's ``RIG_ACCEL_a`` follows the responses of its SEQ:
the remote sensor of corner a is the coupling matrix (:func:`accel_coupling`
by default) times the axes' second difference of the unquantised positions,
``acc_a[k] = sum_b C[a, b] (x_b[k] - 2 x_b[k-1] + x_b[k-2]) rate^2 / 1000``
m/s^2 (x in mm, at rest before tick 0), in the DBC's 0.01 m/s^2 steps
(:func:`expected_accel` computes it). RIG_COUNTERS carries page 5
(FAULTS_EXT) when N > 1, and the status FAULT_AXIS.

Injection (like ``rigtarget --inject``): ``drop``, ``dup``, ``swap``, ``crc``
(a bad CRC), ``dlc`` (the frame a byte short: a bad DLC) at a response frame
SEQ, ``stall`` (no more ticks) at a response frame SEQ; the same per stream as ``KIND@STREAM``, e.g. ``{"drop@RIG_RESPONSE_3":
40}`` or ``{"stall@RIG_ACCEL_2": 10}`` (that stream alone goes silent from that
SEQ on); ``fault`` at a drive sample (UNDERRUN, or bit ``fault_bit`` of
FAULTS, with ``fault_axis`` in the status and ``faults_ext`` in FAULTS_EXT),
``drop_force`` at a force frame SEQ (``drop@RIG_FORCE``), and ``drop_ack``:
the number of parameter requests ignored before answering.
"""

from __future__ import annotations

import re
import threading
import time
from pathlib import Path

import can
import cantools
from crccheck.crc import Crc8SaeJ1850

_ROOT = Path(__file__).resolve().parents[2]
DBC = cantools.database.load_file(str(_ROOT / "can_dbc" / "rig.dbc"))
#: The parameters PROTOCOL.md's parameter table marks "per axis" (its access column).
PER_AXIS = frozenset(
    m.group(1) for m in re.finditer(r"^\| \d+ \| (\w+) \|.*\bper axis\b",
                                    (_ROOT / "can_dbc" / "PROTOCOL.md").read_text(), re.M))
#: The largest N (PROTOCOL.md: "A target runs 1 ... 4 coupled axes").
AXES_MAX = 4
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
    "WARP_WEIGHT": 0,
}
#: RIG_COUNTERS' pages (its multiplexer) a single-axis target sends: page ->
#: signal names; FAULTS_EXT's page is a target of 2 axes or more's (PROTOCOL.md).
COUNTER_PAGES: dict[int, list[str]] = {}
for _s in DBC.get_message_by_name("RIG_COUNTERS").signals:
    for _p in _s.multiplexer_ids or ():
        COUNTER_PAGES.setdefault(_p, []).append(_s.name)
#: ... and of a target of 2 axes or more (page 5 too).
COUNTER_PAGES_AXES = dict(COUNTER_PAGES)
COUNTER_PAGES = {p: n for p, n in COUNTER_PAGES.items() if "FAULTS_EXT" not in n}
#: Injection kinds that name a frame of a stream (``KIND`` alone: RIG_RESPONSE).
STREAM_INJECTIONS = ("drop", "dup", "swap", "crc", "dlc")


def stream(name: str, axis: int) -> str:
    """Axis `axis`'s DBC name of axis 1's stream `name` (RIG_DRIVE -> RIG_DRIVE_2)."""
    return name if axis == 1 else f"{name}_{axis}"


def accel_coupling(axes: int) -> list[list[float]]:
    """The default coupling of the remote sensors: 1 on the diagonal, 0.25 elsewhere."""
    return [[1.0 if a == b else 0.25 for b in range(axes)] for a in range(axes)]


def expected_accel(x_mm, rate_hz: float, coupling) -> "list[list[float]]":
    """What RIG_ACCEL_a carries (m/s^2, 0.01 steps) for unquantised positions
    ``x_mm[k][b]`` (ticks k, axes b), at rest (0) before tick 0."""
    axes = len(coupling)
    prev1, prev2 = [0.0] * axes, [0.0] * axes
    out = []
    for row in x_mm:
        d2 = [row[b] - 2 * prev1[b] + prev2[b] for b in range(axes)]
        out.append([_accel_raw(sum(coupling[a][b] * d2[b] for b in range(axes)), rate_hz) / 100
                    for a in range(axes)])
        prev2, prev1 = prev1, list(row)
    return out


def _accel_raw(d2_mm: float, rate_hz: float) -> int:
    """A second difference, mm per tick^2, as RIG_ACCEL's raw s16 (0.01 m/s^2)."""
    return max(-32768, min(32767, int(round(d2_mm * rate_hz ** 2 / 1000 * 100))))


def frame_crc(frame_id: int, data: bytes) -> int:
    """PROTOCOL.md's E2E CRC: CRC-8/SAE-J1850 over the id (2 bytes BE) and bytes 1.."""
    return Crc8SaeJ1850.calc(bytes([(frame_id >> 8) & 0x07, frame_id & 0xFF]) + bytes(data[1:]))


class FakeTarget(threading.Thread):
    def __init__(self, channel: str, *, node: int = 1, capacity: int = 2048,
                 rate_hz: int = 1000, alpha: float = 0.3, inject: dict | None = None,
                 load_cell_n_per_mm: float | None = None, axes: int = 1,
                 sensors: bool = True, coupling: list[list[float]] | None = None):
        super().__init__(daemon=True)
        if not 1 <= axes <= AXES_MAX:
            raise ValueError(f"axes must be 1..{AXES_MAX}, got {axes}")
        self.axes = axes
        #: Remote sensors (STREAM_ACCEL can be 1): a coupled specimen of 2 axes or more.
        self.sensors = sensors and axes > 1
        self.coupling = coupling or accel_coupling(axes)
        self.bus = can.Bus(interface="virtual", channel=channel)
        self.db = DBC
        self.off = node - 1
        self.by_id = {m.frame_id + self.off: m for m in self.db.messages}
        self.msg = {m.name: m for m in self.db.messages}
        self.capacity, self.rate_hz, self.alpha = capacity, rate_hz, alpha
        self.load_cell = load_cell_n_per_mm
        self.force_frames = 0
        self.inject = {}
        for k, v in (inject or {}).items():
            if k == "drop_force":
                k = "drop@RIG_FORCE"
            elif k in STREAM_INJECTIONS:
                k = f"{k}@RIG_RESPONSE"
            self.inject[k] = v
        self.drive_axis = {stream("RIG_DRIVE", a): a - 1 for a in range(1, AXES_MAX + 1)}
        self.errors: list[str] = []
        req = self.db.get_message_by_name("RIG_PARAM_REQUEST")
        self.param_ids = {s.name: s.multiplexer_ids[0] for s in req.signals if s.multiplexer_ids}
        self.params = {self.param_ids[k]: v for k, v in DEFAULT_PARAMS.items()}
        self.params[self.param_ids["RATE_HZ"]] = rate_hz
        self.params[self.param_ids["BUFFER_CAPACITY"]] = capacity
        self.params[self.param_ids["AXES"]] = axes
        #: Axis a's values of the per-axis parameters: axis_params[a][pid]
        #: (axis 1's are self.params').
        self.axis_params = [self.params] + [
            {self.param_ids[n]: DEFAULT_PARAMS[n] for n in PER_AXIS} for _ in range(1, axes)]
        self.state, self.faults = 0, 0
        self.fault_axis, self.faults_ext = 0, 0
        self.last_ctr: dict[int, int | None] = {}
        self.tx_ctr: dict[str, int] = {}
        self.heartbeats = 0
        #: What RIG_COUNTERS carries (raw values; absent names are 0).
        self.counters: dict[str, int] = {}
        self.stop_evt = threading.Event()
        self._reset_drive()

    # frames -------------------------------------------------------------
    def send(self, name, signals, *, bad_crc=False, short=False):
        """One frame; `bad_crc` spoils its CRC, `short` sends it a byte short (a
        bad DLC) with its CRC over what is sent."""
        m = self.msg[name]
        c = (self.tx_ctr.get(name, -1) + 1) & 15
        self.tx_ctr[name] = c
        data = bytearray(m.encode({"CRC": 0, "COUNTER": c, **signals}, scaling=False,
                                  strict=False))
        fid = m.frame_id + self.off
        if short:
            data = data[:-1]
        data[0] = frame_crc(fid, data) ^ (0x5A if bad_crc else 0)
        self.bus.send(can.Message(arbitration_id=fid, data=bytes(data), is_extended_id=False))

    @property
    def buf(self) -> list[int]:
        """Axis 1's drive buffer."""
        return self.bufs[0]

    @property
    def x(self) -> float:
        """Axis 1's position, mm (unquantised)."""
        return self.xs[0]

    def _reset_drive(self):
        self.bufs: list[list[int]] = [[] for _ in range(self.axes)]
        self.expected_seqs = [0] * self.axes
        self.n = 0
        self.tick = 0
        self.xs = [0.0] * self.axes
        self.x_hist = [[0.0] * self.axes, [0.0] * self.axes]  # x[k-1], x[k-2]
        self.u_prev = [0.0] * self.axes
        self.out: list[list[int]] = []  # per tick: every axis's position, raw
        self.out_force: list[int] = []
        self.out_acc: list[list[int]] = []
        self.resp_seq = 0
        self.held: dict[str, dict] = {}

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
                self.fault_axis, self.faults_ext = 0, 0
        elif m.name == "RIG_PARAM_REQUEST":
            if self.inject.get("drop_ack", 0) > 0:  # a request lost on the way
                self.inject["drop_ack"] -= 1
                return
            pid = sig["PARAM_ID"]
            name = next(s.name for s in m.signals if s.multiplexer_ids and
                        pid in s.multiplexer_ids)
            result = 0
            axis = sig["AXIS"]
            store = self.params
            if axis >= self.axes or (axis != 0 and name not in PER_AXIS):
                result = 7  # BAD_AXIS
            elif name == "LIMIT_WARP" and sig["OP"] == 1 and sig[name] != 0 and self.axes == 1:
                result = 5  # UNSUPPORTED on one axis
            elif name == "STREAM_ACCEL" and sig["OP"] == 1 and sig[name] != 0 \
                    and not self.sensors:
                result = 5  # UNSUPPORTED without remote sensors (and on one axis)
            elif name == "STREAM_FORCE" and sig["OP"] == 1 and sig[name] == 1 \
                    and self.load_cell is None:
                result = 5  # UNSUPPORTED (PROTOCOL.md: no load cell)
            else:
                store = self.axis_params[axis]
                if sig["OP"] == 1:
                    store[pid] = sig[name]
            value = 0 if result == 7 else store.get(pid, 0)
            self.send("RIG_PARAM_ACK", {"OP": sig["OP"], "PARAM_ID": pid, "AXIS": axis,
                                        name: value, "RESULT": result})
        elif m.name in self.drive_axis and self.drive_axis[m.name] >= self.axes:
            self.errors.append(f"{m.name} on a target of {self.axes} axes (an unknown id)")
        elif m.name in self.drive_axis and self.state in (1, 2):
            a = self.drive_axis[m.name]
            if sig["SEQ"] != self.expected_seqs[a]:
                self.errors.append(f"{m.name} SEQ {sig['SEQ']} != {self.expected_seqs[a]}"
                                   if a else f"drive SEQ {sig['SEQ']} != {self.expected_seqs[a]}")
                self._fault(5)
                return
            self.expected_seqs[a] += 1
            self.bufs[a] += [sig["SAMPLE0"], sig["SAMPLE1"]]
            if len(self.bufs[a]) > self.capacity:
                self.errors.append("buffer overflow")
                self._fault(7)

    def _fault(self, bit, axis=0, ext=0):
        self.state = 4
        self.faults |= 1 << bit
        self.fault_axis = self.fault_axis or axis
        self.faults_ext |= ext

    def _run_ticks(self):
        while self.state == 2 and all(self.bufs) and self.tick < self.n:
            if "stall" in self.inject and self.resp_seq >= self.inject["stall"]:
                return
            if "fault" in self.inject and self.tick >= self.inject["fault"]:
                self._fault(self.inject.get("fault_bit", 0), self.inject.get("fault_axis", 0),
                            self.inject.get("faults_ext", 0))
                return
            for a in range(self.axes):
                u = self.bufs[a].pop(0) / 100.0
                self.xs[a] += self.alpha * (self.u_prev[a] - self.xs[a])
                self.u_prev[a] = u
            x1, x2 = self.x_hist
            d2 = [self.xs[b] - 2 * x1[b] + x2[b] for b in range(self.axes)]
            self.out_acc.append([
                _accel_raw(sum(self.coupling[a][b] * d2[b] for b in range(self.axes)),
                           self.rate_hz) for a in range(self.axes)])
            self.x_hist = [list(self.xs), x1]
            self.out.append([int(round(x * 100)) for x in self.xs])
            self.out_force.append(int(round(-(self.load_cell or 0.0) * self.xs[0] / 4.0)))
            self.tick += 1
            if len(self.out) == 2 or self.tick == self.n:
                if len(self.out) == 1:
                    self.out.append(self.out[0])
                    self.out_force.append(self.out_force[0])
                    self.out_acc.append(self.out_acc[0])
                self._respond(self.out, self.out_force, self.out_acc)
                self.out, self.out_force, self.out_acc = [], [], []
        if self.state == 2 and self.tick >= self.n:
            if self.inject.get("fault_at_end"):  # a limit at the last sample
                self._fault(3)
            else:
                self.state = 3

    def _respond(self, pos, force, acc):
        seq = self.resp_seq
        self.resp_seq += 1
        if self.params[self.param_ids["STREAM_FORCE"]] == 1:
            self._send_stream("RIG_FORCE", {"SEQ": seq, "FORCE0": force[0], "FORCE1": force[1]})
        for a in range(self.axes):
            self._send_stream(stream("RIG_RESPONSE", a + 1),
                              {"SEQ": seq, "POSITION0": pos[0][a], "POSITION1": pos[1][a]})
        if self.params[self.param_ids["STREAM_ACCEL"]] == 1:
            for a in range(self.axes):
                self._send_stream(stream("RIG_ACCEL", a + 1),
                                  {"SEQ": seq, "ACCEL0": acc[0][a], "ACCEL1": acc[1][a]})

    def _send_stream(self, name, frame):
        """One frame of a target-to-host stream, with that stream's injections."""
        seq = frame["SEQ"]
        inj = {k.split("@")[0]: v for k, v in self.inject.items() if k.endswith("@" + name)}
        if "stall" in inj and seq >= inj["stall"] or inj.get("drop") == seq:
            return
        if inj.get("swap") == seq:
            self.held[name] = frame
            return
        if name == "RIG_FORCE":
            self.force_frames += 1
        self.send(name, frame, bad_crc=inj.get("crc") == seq, short=inj.get("dlc") == seq)
        if name in self.held:
            self.send(name, self.held.pop(name))
        if inj.get("dup") == seq:
            self.send(name, frame)

    def _send_status(self):
        free = min(self.capacity - len(b) for b in self.bufs)
        self.send("RIG_STATUS", {"STATE": self.state, "FAULTS": self.faults,
                                 "FREE_SAMPLES": max(0, free),
                                 "RAMPING": 0, "FAULT_AXIS": self.fault_axis,
                                 "TICK": self.tick & 0xFFFFFF})
        self.status_state = self.state

    def run(self):
        next_status = 0.0
        self.status_state = self.state
        while not self.stop_evt.is_set():
            msg = self.bus.recv(timeout=0.005)
            while msg is not None:
                self._handle(msg)
                msg = self.bus.recv(timeout=0)
            self._run_ticks()
            # as rigtarget: a status at once on a change of state (unless a
            # test injects the periodic statuses of an older target)
            if self.inject.get("mute_status"):  # a target whose statuses stopped
                continue
            if self.state != self.status_state and not self.inject.get("periodic_status_only"):
                self._send_status()
            now = time.monotonic()
            if now >= next_status:
                next_status = now + 0.05
                self._send_status()
                pages = COUNTER_PAGES_AXES if self.axes > 1 else COUNTER_PAGES
                counters = {**self.counters, "FAULTS_EXT": self.faults_ext}
                for page, names in sorted(pages.items()):
                    self.send("RIG_COUNTERS", {"PAGE": page,
                                               **{n: counters.get(n, 0) for n in names}})

    def close(self):
        self.stop_evt.set()
        self.join(2)
        self.bus.shutdown()
