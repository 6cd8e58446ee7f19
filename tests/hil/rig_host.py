"""A minimal host for the HIL target tests: python-can + cantools + can_dbc/rig.dbc only.

Deliberately independent of the ``ilcrig`` package, so these tests check the
protocol itself. Frames are encoded and decoded with cantools; the only thing
done by hand is the CRC-8 SAE J1850 that PROTOCOL.md defines.
"""

from __future__ import annotations

import os
import subprocess
import threading
import time
from pathlib import Path

import can
import cantools

REPO = Path(__file__).resolve().parents[2]
DBC_PATH = REPO / "can_dbc" / "rig.dbc"
RIGTARGET = REPO / "build" / "rigtarget"
DB = cantools.database.load_file(str(DBC_PATH))
#: RIG_COUNTERS' pages: the values of its multiplexer in the DBC; the page of
#: FAULTS_EXT comes from a target of 2 axes or more only (PROTOCOL.md).
COUNTER_PAGES_AXES = {p for s in DB.get_message_by_name("RIG_COUNTERS").signals
                      for p in (s.multiplexer_ids or ())}
COUNTER_PAGES = COUNTER_PAGES_AXES - set(
    DB.get_message_by_name("RIG_COUNTERS").get_signal_by_name("FAULTS_EXT").multiplexer_ids)
STATES = {0: "IDLE", 1: "ARMED", 2: "RUNNING", 3: "DONE", 4: "FAULT"}


def _crc_table() -> list[int]:
    t = []
    for i in range(256):
        c = i
        for _ in range(8):
            c = ((c << 1) ^ 0x1D) & 0xFF if c & 0x80 else (c << 1) & 0xFF
        t.append(c)
    return t


_T = _crc_table()


def crc8(data: bytes) -> int:
    c = 0xFF
    for b in data:
        c = _T[c ^ b]
    return c ^ 0xFF


def frame_crc(frame_id: int, payload: bytes) -> int:
    return crc8(bytes([(frame_id >> 8) & 0x07, frame_id & 0xFF]) + payload[1:])


def node_id(name: str, node: int) -> int:
    return DB.get_message_by_name(name).frame_id + (node - 1)


def encode(name: str, node: int, counter: int, **signals) -> can.Message:
    """Encodes a message for `node` with its counter and CRC (cantools does the bytes)."""
    msg = DB.get_message_by_name(name)
    fid = msg.frame_id + (node - 1)
    full = {s.name: 0 for s in msg.signals if not s.multiplexer_ids}
    full.update(signals)
    full["COUNTER"] = counter & 0xF
    full["CRC"] = 0
    data = msg.encode(full, strict=False)
    full["CRC"] = frame_crc(fid, data)
    data = msg.encode(full, strict=False)
    return can.Message(arbitration_id=fid, data=data, is_extended_id=False)


def raise_rcvbuf(sock, size: int = 8 << 20) -> None:
    """A free-run target answers a preloaded buffer with a burst of up to 1024
    response frames; the default socket buffer (~300 CAN frames) would drop some."""
    import socket
    for opt in (getattr(socket, "SO_RCVBUFFORCE", 33), socket.SO_RCVBUF):
        try:
            sock.setsockopt(socket.SOL_SOCKET, opt, size)
            return
        except OSError:
            continue


class Target:
    """A running build/rigtarget process."""

    def __init__(self, channel: str, node: int = 1, free_run: bool = True,
                 plant_text: str | None = None, tmp_path: Path | None = None,
                 extra: list[str] | None = None, wrapper: list[str] | None = None):
        args = [*(wrapper or []), str(RIGTARGET), "--channel", channel, "--node", str(node)]
        if free_run:
            args.append("--free-run")
        if plant_text is not None:
            assert tmp_path is not None
            plant = tmp_path / f"plant-node{node}.ini"
            plant.write_text(plant_text)
            args += ["--plant", str(plant)]
        args += extra or []
        self.proc = subprocess.Popen(args, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        self.proc_stderr = ""
        self.ready = self.proc.stdout.readline()
        assert "ready" in self.ready, f"rigtarget did not start: {self.ready!r} {self.proc.stderr.read()}"

    def stop(self, sig=15, timeout=30.0) -> int:
        """Signal the target, wait, and keep its stderr in ``proc_stderr``."""
        if self.proc.poll() is None:
            self.proc.send_signal(sig)
        try:
            _, self.proc_stderr = self.proc.communicate(timeout=timeout)
            return self.proc.returncode
        finally:
            self.proc.stdout.close()
            self.proc.stderr.close()


class Host:
    """One host session for one node: counters, heartbeat, a receive thread."""

    def __init__(self, channel: str, node: int = 1, axes: int = 1):
        self.node = node
        self.axes = axes  # the target's axes: which RIG_COUNTERS pages it sends
        # Only this node's slot (low 5 bits of the id), as the target filters: a host
        # that decodes every node's frames falls behind on a shared bus in the VM.
        self.bus = can.Bus(interface="socketcan", channel=channel, receive_own_messages=False,
                           can_filters=self._filters(node, counters=False))
        raise_rcvbuf(self.bus.socket)
        self.counters = {m.name: 0 for m in DB.messages if m.senders == ["HOST"]}
        self.ids = {node_id(m.name, node): m for m in DB.messages}
        self.lock = threading.Lock()
        self.frames: list[tuple[str, dict, can.Message]] = []
        self.status: dict | None = None
        #: every axis's response and remote-sensor stream: name -> SEQ -> its two samples
        self.streams: dict[str, dict[int, tuple[float, float]]] = {"RIG_RESPONSE": {}}
        #: axis 1's responses (the streams' RIG_RESPONSE entry), and their SEQs as they came
        self.responses = self.streams["RIG_RESPONSE"]
        self.response_order: list[int] = []
        self.bad_crc_rx = 0
        self._hb = None
        self._stop = threading.Event()
        self._rx = threading.Thread(target=self._receive, daemon=True)
        self._rx.start()

    @staticmethod
    def _filters(node: int, counters: bool) -> list[dict]:
        """The target's frames of this node; RIG_COUNTERS (100 frames/s) only on request:
        a host in the slow VM that takes every frame falls behind the target's stream."""
        names = [m.name for m in DB.messages if m.senders == ["RIGTARGET"]
                 and (counters or m.name != "RIG_COUNTERS")]
        return [{"can_id": node_id(n, node), "can_mask": 0x7FF, "extended": False} for n in names]

    # ------------------------------------------------------------ receive
    def _receive(self) -> None:
        while not self._stop.is_set():
            m = self.bus.recv(timeout=0.1)
            if m is None or m.is_extended_id:
                continue
            msg = self.ids.get(m.arbitration_id)
            if msg is None or msg.senders != ["RIGTARGET"]:
                continue
            if frame_crc(m.arbitration_id, bytes(m.data)) != m.data[0]:
                self.bad_crc_rx += 1
                continue
            if msg.name == "RIG_COUNTERS":
                # 100 frames/s that a test reads only now and then: kept raw and decoded
                # when asked for (decoding each one as it comes falls behind in the VM)
                with self.lock:
                    self.frames.append((msg.name, {}, m))
                continue
            d = msg.decode(bytes(m.data), decode_choices=False)
            with self.lock:
                self.frames.append((msg.name, d, m))
                if msg.name == "RIG_STATUS":
                    self.status = d
                elif msg.name == "RIG_RESPONSE":
                    self.response_order.append(d["SEQ"])
                if msg.name.startswith(("RIG_RESPONSE", "RIG_ACCEL")):
                    v = [d[k] for k in d if k not in ("CRC", "COUNTER", "SEQ")]
                    self.streams.setdefault(msg.name, {})[d["SEQ"]] = (v[0], v[1])

    # ------------------------------------------------------------ send
    def send(self, name: str, **signals) -> None:
        c = self.counters[name]
        self.counters[name] = (c + 1) & 0xF
        self.bus.send(encode(name, self.node, c, **signals))

    def command(self, code: str, length: int = 0) -> None:
        codes = {"ARM": 1, "DISARM": 2, "START": 3, "STOP": 4, "ABORT": 5, "RESET": 6}
        self.send("RIG_COMMAND", CODE=codes[code], DRIVE_LENGTH=length)

    def start_heartbeat(self, period: float = 0.02) -> None:
        """The kernel's broadcast manager cycles 16 prepared frames (counter 0..15)."""
        msgs = [encode("RIG_HEARTBEAT", self.node, c) for c in range(16)]
        try:
            self._hb = self.bus.send_periodic(msgs, period)
        except OSError:  # no CAN_BCM in this kernel (the test VM): a thread instead
            stop = threading.Event()

            def beat():
                k = 0
                while not stop.wait(period):
                    self.bus.send(msgs[k % 16])
                    k += 1

            th = threading.Thread(target=beat, daemon=True)
            th.start()
            self._hb = (stop, th)

    def stop_heartbeat(self) -> None:
        if isinstance(self._hb, tuple):
            self._hb[0].set()
            self._hb[1].join(timeout=2)
        elif self._hb is not None:
            self._hb.stop()
        self._hb = None

    @staticmethod
    def axis_message(stream: str, axis: int) -> str:
        """Axis `axis`'s (1..4) message of a per-axis stream: RIG_DRIVE, RIG_DRIVE_2, ..."""
        return stream if axis == 1 else f"{stream}_{axis}"

    def stream_samples(self, name: str) -> list[float]:
        """A response or remote-sensor stream's samples, SEQ 0 on, up to the first gap."""
        with self.lock:
            got = dict(self.streams.get(name, {}))
        out: list[float] = []
        k = 0
        while k in got:
            out.extend(got[k])
            k += 1
        return out

    def param(self, op: str, name: str, value=0, timeout: float = 10.0, axis: int = 1) -> dict:
        pid = {s.name: s.multiplexer_ids[0] for s in DB.get_message_by_name("RIG_PARAM_REQUEST").signals
               if s.multiplexer_ids}[name]
        with self.lock:
            n0 = len(self.frames)
        self.send("RIG_PARAM_REQUEST", OP={"WRITE": 1, "READ": 2}[op], PARAM_ID=pid,
                  AXIS=axis - 1, **{name: value})
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            new, n0 = self._new_frames(n0)
            for n, d, _ in new:
                if n == "RIG_PARAM_ACK" and d["PARAM_ID"] == pid:
                    return d
            time.sleep(0.01)
        raise AssertionError(f"no RIG_PARAM_ACK for {name}")

    # ------------------------------------------------------------ waits
    def _new_frames(self, n0: int) -> tuple[list, int]:
        """The frames received since index n0 (a copy taken under the lock) and
        the index reached. Each wait looks at every frame once: rescanning all
        frames since the wait began, under the lock, at every poll grew with the
        play and starved the receive thread in the VM."""
        with self.lock:
            end = len(self.frames)
            return self.frames[n0:end], end

    def wait_status(self, pred, timeout: float = 20.0, fresh: bool = True) -> dict:
        with self.lock:
            n0 = len(self.frames) if fresh else 0
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            new, n0 = self._new_frames(n0)
            for n, d, _ in new:
                if n == "RIG_STATUS" and pred(d):
                    return d
            time.sleep(0.02)
        raise AssertionError(f"status condition not met within {timeout} s; last {self.status}")

    def wait_state(self, state: str, timeout: float = 20.0) -> dict:
        return self.wait_status(lambda d: STATES[d["STATE"]] == state, timeout)

    def fresh_counts(self, timeout: float = 20.0) -> dict:
        """Counters from a complete set of pages (every page of the DBC's
        multiplexer a target of ``self.axes`` axes sends) sent after this call."""
        self.bus.set_filters(self._filters(self.node, counters=True))
        try:
            return self._fresh_counts(timeout)
        finally:
            self.bus.set_filters(self._filters(self.node, counters=False))

    def _fresh_counts(self, timeout: float) -> dict:
        with self.lock:
            n0 = len(self.frames)
        deadline = time.monotonic() + timeout
        counters = DB.get_message_by_name("RIG_COUNTERS")
        pages = {}
        while time.monotonic() < deadline:
            new, n0 = self._new_frames(n0)
            raw = [m for n, _, m in new if n == "RIG_COUNTERS"]
            for m in raw:
                d = counters.decode(bytes(m.data), decode_choices=False)
                pages[d["PAGE"]] = d
            if set(pages) == (COUNTER_PAGES if self.axes == 1 else COUNTER_PAGES_AXES):
                out = {}
                for d in pages.values():
                    out.update({k: v for k, v in d.items() if k not in ("CRC", "COUNTER", "PAGE")})
                return out
            time.sleep(0.02)
        raise AssertionError("no complete RIG_COUNTERS set")

    # ------------------------------------------------------------ play
    def play(self, drive_mm: list[float], timeout: float = 120.0, capacity: int = 2048,
             margin: int = 64) -> list[float]:
        """ARM, preload, START, stream under flow control, wait for DONE; returns positions."""
        n = len(drive_mm)
        with self.lock:
            self.responses.clear()
            self.response_order.clear()
        self.command("ARM")
        self.wait_state("ARMED")
        pairs = [(drive_mm[i], drive_mm[i + 1] if i + 1 < n else drive_mm[i]) for i in range(0, n, 2)]
        sent = 0
        seq = 0
        while seq < len(pairs) and 2 * (seq + 1) <= capacity - margin:
            self.send("RIG_DRIVE", SEQ=seq, SAMPLE0=pairs[seq][0], SAMPLE1=pairs[seq][1])
            seq += 1
            sent += 2
        self.command("START", n)
        deadline = time.monotonic() + timeout
        while seq < len(pairs):
            with self.lock:
                got = 2 * len(self.responses)
            while seq < len(pairs) and sent + 2 - got <= capacity - margin:
                self.send("RIG_DRIVE", SEQ=seq, SAMPLE0=pairs[seq][0], SAMPLE1=pairs[seq][1])
                seq += 1
                sent += 2
            assert time.monotonic() < deadline, "drive did not stream in time"
            time.sleep(0.002)
        self.wait_state("DONE", timeout=max(5.0, deadline - time.monotonic()))
        deadline2 = time.monotonic() + 10
        while time.monotonic() < deadline2:
            with self.lock:
                if len(self.responses) >= len(pairs):
                    break
            time.sleep(0.01)
        with self.lock:
            pos = []
            for k in range(len(pairs)):
                pos.extend(self.responses[k])
        return pos[:n]

    def close(self) -> None:
        self.stop_heartbeat()
        self._stop.set()
        self._rx.join(timeout=2)
        self.bus.shutdown()


def fit(ref: list[float], x: list[float]) -> float:
    """The paper's eq. 9 in %: 1 - mean|x-r|^2 / mean|r|^2."""
    num = sum((a - b) ** 2 for a, b in zip(x, ref))
    den = sum(a * a for a in ref)
    return 100.0 * (1.0 - num / den)


def env_timeout_ms() -> int:
    return int(os.environ.get("ILCRIG_HIL_HEARTBEAT_MS", "1500"))
