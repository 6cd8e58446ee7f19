"""Talking to a rig target over CAN: the only module of ilcrig that imports python-can.

Frames are encoded and decoded by :mod:`ilcrig.protocol` (the DBC-derived
codec); this module opens the bus, keeps the heartbeat, and runs the
sequences of ``can_dbc/PROTOCOL.md``.

A play (:meth:`Rig.play`) follows PROTOCOL.md's sequence: RESET if the target
is DONE or FAULT, ARM (which resynchronises the alive counters and re-homes
the virtual rig), preload the drive buffer, START(n), stream the rest under
flow control (at most ``window`` samples sent but not yet answered), capture
the response with a sequence check, STOP. :meth:`Rig.play_with_force` also
records the load cell (``STREAM_FORCE``: a ``RIG_FORCE`` frame after every
response frame, checked the same way).

**Heartbeat.** It runs for the whole session through python-can's
``send_periodic`` with the 16 prepared frames of one counter cycle. On
SocketCAN that is the kernel's broadcast manager (``can-bcm``): the kernel
sends it even when this process is slow or busy, so the heartbeat means
"the host process is alive" and a slow host never faults the target; a host
that hangs during a play is still caught by the target's underrun check.
Where the interface has no such cyclic sender (python-can's ``virtual``
interface, a kernel without ``can-bcm``) python-can's thread sends it, and
:attr:`Rig.heartbeat_by` says which.

A capture is refused -- never returned -- when a response frame is lost,
duplicated or out of order, has a bad CRC, when the stream stalls, when the
target reports FAULT or stops answering. The error names what happened and
the sample. Any failure or Ctrl-C during a play sends STOP, so the target
ramps to a safe hold.

**Several axes** (protocol 3, :meth:`Rig.play_axes`): the same play on every
axis of the target at once. The drive frames go SEQ by SEQ, axis 1 first
(``RIG_DRIVE``, ``RIG_DRIVE_2``, ...), each stream with its own alive
counter; the flow-control credit is the least response received over the
axes; every axis's response (and remote sensor, ``STREAM_ACCEL``) is checked
as above, and a refusal names the stream (``RIG_RESPONSE_3``). One code path
plays one axis and N.

A :class:`Rig` is a callable ``drive -> response`` (arrays of shape (n,), mm,
at :attr:`Rig.rate_hz`): the ``plant`` of :func:`ilcrig.ilc.iterate`.
"""

from __future__ import annotations

import contextlib
import ctypes
import errno
import os
import select
import socket
import threading
import time
import warnings
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, NoReturn

import can
import can.broadcastmanager
import numpy as np
from numpy.typing import ArrayLike, NDArray

from ilcrig import _checks, protocol
from ilcrig.errors import (
    CaptureError,
    InputError,
    InputTypeError,
    NoTargetError,
    RigError,
    TargetFaultError,
)
from ilcrig.protocol import Command, Decoded, FrameError, Op, ParamResult, State

__all__ = ["PARAM_ATTEMPTS", "AxesPlay", "Rig", "open_bus", "vcan_available"]

#: What the host listens to (kernel filter): not the counters (100 frames/s,
#: taken only by :meth:`Rig.counters`) nor the optional valve and force
#: streams, so a slow host keeps up; a play with the force adds ``RIG_FORCE``
#: for its duration.
_LISTEN = ("RIG_PARAM_ACK", "RIG_STATUS", "RIG_RESPONSE")
#: Why an optional stream's parameter answered UNSUPPORTED (after "target on X node N").
_NO_SENSOR = {
    "STREAM_FORCE": "has no load cell (its plant file's load_cell.capacity_kn is 0): "
    "no force to record",
    "STREAM_ACCEL": "has no remote sensors (STREAM_ACCEL is UNSUPPORTED: its plant file has no "
    "coupled specimen with accelerometers, specimen.accel_*): no acceleration to record",
}
#: Requests of one parameter read or write before "no target answering".
PARAM_ATTEMPTS = 3
#: Shortest wait, s, for the target to confirm a STOP sent because a play failed
#: or was interrupted (see :meth:`Rig._wait_not_running`).
STOP_CONFIRM_S = 2.0
#: Samples of flow-control margin below the target's buffer capacity.
_WINDOW_MARGIN = 64

#: Where Linux says how many received frames a CPU may queue before the
#: protocol stack takes them (``net.core.netdev_max_backlog``, 1000 on a stock
#: kernel). Every CAN frame passes it (vcan's, and a sender's own loopback
#: copy on a real interface); past it the kernel drops frames without a word.
_BACKLOG_SYSCTL = "/proc/sys/net/core/netdev_max_backlog"
#: Frames of that backlog left to everything else on the bus (other nodes'
#: status and heartbeats).
_BACKLOG_MARGIN = 64
#: A window below this many samples (a small backlog) is warned about.
_SMALL_WINDOW = 256
#: Linux's per-CPU packet counters; the second column (hex) counts the frames
#: dropped at a full backlog.
_SOFTNET_STAT = "/proc/net/softnet_stat"

#: Linux's SO_RCVBUFFORCE (asm-generic/socket.h), which CPython's socket module
#: does not define: a receive buffer past ``net.core.rmem_max`` (CAP_NET_ADMIN).
#: Without it the buffer stayed at rmem_max (212 kB on a stock kernel), and so
#: did the flow-control window (416 samples) and the batches of a play.
_SO_RCVBUFFORCE = getattr(socket, "SO_RCVBUFFORCE", 33)

#: A progress callback: ``(samples received, samples in the play)``.
Progress = Callable[[int, int], Any]


# --------------------------------------------------------------------------
# bus
# --------------------------------------------------------------------------


def open_bus(interface: str | None = None, channel: str | None = None, **kwargs: Any) -> can.BusABC:
    """Open a python-can bus with python-can's own conventions.

    Arguments left as None come from ``CAN_INTERFACE`` / ``CAN_CHANNEL`` and
    python-can's configuration file, exactly as ``can.Bus()`` resolves them.
    On SocketCAN the socket's receive buffer is raised to 4 MiB (a free-run
    target answers a preloaded buffer with a burst of frames).

    Parameters
    ----------
    interface : str, optional
        python-can interface name, e.g. ``"socketcan"``.
    channel : str, optional
        Channel, e.g. ``"vcan0"``.
    **kwargs
        Passed on to :class:`can.Bus`.

    Returns
    -------
    can.BusABC

    Raises
    ------
    NoTargetError
        The bus cannot be opened (no such interface or channel).
    """
    try:
        bus = can.Bus(channel=channel, interface=interface, **kwargs)
    except (can.CanError, OSError, ValueError, ImportError, NotImplementedError) as exc:
        where = f"{interface or '(configured interface)'} {channel or '(configured channel)'}"
        raise NoTargetError(f"cannot open CAN bus {where}: {exc}") from exc
    sock = getattr(bus, "socket", None)
    if isinstance(sock, socket.socket):  # room for a whole flow-control window
        for opt in (_SO_RCVBUFFORCE, socket.SO_RCVBUF):
            try:
                sock.setsockopt(socket.SOL_SOCKET, opt, 4 << 20)
                break
            except OSError:
                continue
    return bus


def vcan_available(channel: str = "vcan0") -> bool:
    """True when SocketCAN `channel` can be bound here.

    Parameters
    ----------
    channel : str, optional
        Interface name.

    Returns
    -------
    bool
    """
    try:
        with socket.socket(socket.AF_CAN, socket.SOCK_RAW, socket.CAN_RAW) as s:
            s.bind((channel,))
        return True
    except (OSError, AttributeError):
        return False


# --------------------------------------------------------------------------
# frame I/O of a play
# --------------------------------------------------------------------------

#: struct can_frame of <linux/can.h>: 32-bit id with flags, length, 3 pad, 8 data.
_CAN_FRAME_BYTES = 16
_CAN_EFF_FLAG = 0x80000000
_CAN_RTR_FLAG = 0x40000000
_CAN_ERR_FLAG = 0x20000000
#: Frames per system call (and per receive batch).
_BATCH = 4096
#: Send attempts on a full transmit queue (ENOBUFS/EAGAIN) without progress, 1 ms apart.
_SEND_ATTEMPTS = 200

# struct iovec, msghdr and mmsghdr of <sys/socket.h> on Linux, as aligned numpy
# records (the C layout): pointers and size_t are uintp, socklen_t 32 bits.
_IOVEC = np.dtype([("base", np.uintp), ("len", np.uintp)], align=True)
_MSGHDR = np.dtype(
    [
        ("name", np.uintp),
        ("namelen", np.uint32),
        ("iov", np.uintp),
        ("iovlen", np.uintp),
        ("control", np.uintp),
        ("controllen", np.uintp),
        ("flags", np.intc),
    ],
    align=True,
)
_MMSGHDR = np.dtype([("hdr", _MSGHDR), ("len", np.uintc)], align=True)
#: msg_flags of a datagram longer than its buffer.
_MSG_TRUNC = getattr(socket, "MSG_TRUNC", 0x20)

Frames = tuple[NDArray[np.int64], NDArray[np.bool_], NDArray[np.uint8], NDArray[np.uint8]]
_MMsgCalls = tuple[Callable[..., int], Callable[..., int]]

#: The per-frame fallback has been reported (once per process).
_fallback_reported = False


def _libc_mmsg() -> _MMsgCalls | None:
    """libc's ``sendmmsg`` and ``recvmmsg`` through ctypes, or None where it has none."""
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        send, recv = libc.sendmmsg, libc.recvmmsg
    except (OSError, AttributeError):
        return None
    send.argtypes = [ctypes.c_int, ctypes.c_void_p, ctypes.c_uint, ctypes.c_int]
    send.restype = ctypes.c_int
    recv.argtypes = [ctypes.c_int, ctypes.c_void_p, ctypes.c_uint, ctypes.c_int, ctypes.c_void_p]
    recv.restype = ctypes.c_int
    return send, recv


def _report_fallback(why: str) -> None:
    """Say once per process that a play's frames go one system call each."""
    global _fallback_reported
    if not _fallback_reported:
        _fallback_reported = True
        warnings.warn(
            f"{why}: the frames of a play go one send/recv system call each (a slower play)",
            RuntimeWarning,
            stacklevel=3,
        )


class _MMsgFrames:
    """Batches of ``struct can_frame`` on a datagram socket: one ``sendmmsg`` or
    ``recvmmsg`` per batch of up to ``_BATCH`` frames.

    The vectors the kernel reads (one ``mmsghdr`` and one ``iovec`` per frame,
    each pointing at a 16-byte row of a frame buffer) are built once, one set
    for sending and one for receiving, and reused by every call.

    Parameters
    ----------
    sock : socket.socket
        A datagram socket (python-can's CAN_RAW socket; any datagram socket
        carries the same 16-byte records).
    calls : tuple
        ``(sendmmsg, recvmmsg)`` of :func:`_libc_mmsg`.
    """

    def __init__(self, sock: socket.socket, calls: _MMsgCalls) -> None:
        self.sock = sock
        self._sendmmsg, self._recvmmsg = calls
        self.tx, self._tx_iov, self._tx_msgs = self._vectors()
        self.rx, self._rx_iov, self._rx_msgs = self._vectors()

    @staticmethod
    def _vectors() -> tuple[NDArray[np.uint8], NDArray[Any], NDArray[Any]]:
        rows = np.arange(_BATCH, dtype=np.uintp)
        buf = np.zeros((_BATCH, _CAN_FRAME_BYTES), dtype=np.uint8)
        iov = np.zeros(_BATCH, dtype=_IOVEC)
        iov["base"] = buf.ctypes.data + _CAN_FRAME_BYTES * rows
        iov["len"] = _CAN_FRAME_BYTES
        msgs = np.zeros(_BATCH, dtype=_MMSGHDR)
        msgs["hdr"]["iov"] = iov.ctypes.data + _IOVEC.itemsize * rows
        msgs["hdr"]["iovlen"] = 1
        return buf, iov, msgs

    def send(self, frame_id: int | NDArray[np.int64], data: NDArray[np.uint8]) -> None:
        """Send one frame per row of `data` (shape (k, dlc)), in order: of id
        `frame_id`, or of id ``frame_id[i]`` for row i (an array of shape (k,)).

        Raises
        ------
        OSError
            The kernel refused a frame (other than a full queue), or the queue
            stayed full for ``_SEND_ATTEMPTS`` ms.
        """
        k, dlc = data.shape
        fd = self.sock.fileno()
        heads = _id_words(frame_id, k)
        idle = 0
        for start in range(0, k, _BATCH):
            m = min(k - start, _BATCH)
            tx = self.tx[:m]
            tx[:] = 0
            tx[:, 0:4] = heads[start : start + m]
            tx[:, 4] = dlc
            tx[:, 8 : 8 + dlc] = data[start : start + m]
            sent = 0
            while sent < m:
                addr = self._tx_msgs.ctypes.data + sent * _MMSGHDR.itemsize
                r = self._sendmmsg(fd, addr, m - sent, socket.MSG_DONTWAIT)
                if r > 0:
                    sent, idle = sent + r, 0
                    continue
                err = ctypes.get_errno()
                if err == errno.EINTR:
                    continue
                idle += 1
                if err not in (errno.ENOBUFS, errno.EAGAIN) or idle >= _SEND_ATTEMPTS:
                    raise OSError(err, os.strerror(err))
                time.sleep(0.001)

    def recv(self, timeout: float) -> NDArray[np.uint8]:
        """Every frame queued now (up to ``_BATCH``), waiting up to `timeout` s for
        the first: shape (k, 16); a record of another size (cut short) is dropped.

        Raises
        ------
        OSError
            The receive failed (other than nothing queued).
        """
        if not select.select([self.sock], [], [], timeout)[0]:
            return self.rx[:0].copy()
        fd = self.sock.fileno()
        while True:
            r = self._recvmmsg(fd, self._rx_msgs.ctypes.data, _BATCH, socket.MSG_DONTWAIT, None)
            if r >= 0:
                break
            err = ctypes.get_errno()
            if err == errno.EAGAIN:
                r = 0
                break
            if err != errno.EINTR:
                raise OSError(err, os.strerror(err))
        got = self._rx_msgs[:r]
        cut = (got["hdr"]["flags"] & _MSG_TRUNC) != 0
        whole: NDArray[np.bool_] = (got["len"] == _CAN_FRAME_BYTES) & ~cut
        return self.rx[:r][whole]


class _FrameIO:
    """Sending and receiving frames of a play a batch at a time.

    On SocketCAN it reads and writes ``struct can_frame`` on python-can's own
    socket (the kernel filters python-can set apply): no ``can.Message`` per
    frame, which is what bounded a play to a few hundred samples a second in
    the with-vcan VM, and one ``sendmmsg``/``recvmmsg`` system call per batch
    (:class:`_MMsgFrames`). Where libc or the kernel has no such call, one
    ``send``/``recv`` per frame (said once, :func:`_report_fallback`). Any
    other python-can interface goes through the bus.

    Parameters
    ----------
    bus : can.BusABC
    sock : socket.socket, optional
        The datagram socket of the frames. Default: the bus's own CAN_RAW
        socket, if it has one.
    """

    def __init__(self, bus: can.BusABC, sock: socket.socket | None = None) -> None:
        self.bus = bus
        if sock is None:
            own = getattr(bus, "socket", None)
            if (
                isinstance(own, socket.socket)
                and own.family == getattr(socket, "AF_CAN", -1)
                and own.type == socket.SOCK_RAW
            ):
                sock = own
        self.sock = sock
        self.mmsg: _MMsgFrames | None = None
        if sock is not None:
            calls = _libc_mmsg()
            if calls is not None:
                self.mmsg = _MMsgFrames(sock, calls)
            else:
                _report_fallback("this C library has no sendmmsg/recvmmsg")

    def _no_mmsg(self, exc: OSError) -> bool:
        """Fall back to a call per frame when the kernel lacks the batch calls."""
        if exc.errno != errno.ENOSYS:
            return False
        self.mmsg = None
        _report_fallback("this kernel has no sendmmsg/recvmmsg")
        return True

    def send(
        self, frame_id: int | NDArray[np.int64], data: NDArray[np.uint8], start: int, stop: int
    ) -> int:
        """Send frames ``data[start:stop]``; return `stop`.

        `frame_id` is the id of every row, or an array of shape (len(data),):
        row i's id (a play of several axes interleaves their streams).
        """
        if stop <= start:
            return start
        dlc = data.shape[1]
        ids = np.broadcast_to(np.asarray(frame_id, dtype=np.int64), (data.shape[0],))[start:stop]
        if self.mmsg is not None:
            try:
                self.mmsg.send(ids, data[start:stop])
                return stop
            except OSError as exc:
                if not self._no_mmsg(exc):
                    raise RigError(f"cannot send on {self.bus.channel_info}: {exc}") from exc
        if self.sock is None:
            for fid, row in zip(ids.tolist(), data[start:stop], strict=True):
                self._send_msg(
                    can.Message(arbitration_id=fid, data=bytes(row), is_extended_id=False, dlc=dlc)
                )
            return stop
        buf = np.zeros((stop - start, _CAN_FRAME_BYTES), dtype=np.uint8)
        buf[:, 0:4] = _id_words(ids, stop - start)
        buf[:, 4] = dlc
        buf[:, 8 : 8 + dlc] = data[start:stop]
        raw = memoryview(buf.tobytes())
        for i in range(0, len(raw), _CAN_FRAME_BYTES):
            frame = raw[i : i + _CAN_FRAME_BYTES]
            for attempt in range(_SEND_ATTEMPTS):
                try:
                    self.sock.send(frame)
                    break
                except OSError as exc:  # ENOBUFS: a real interface's queue is full
                    if attempt == _SEND_ATTEMPTS - 1 or exc.errno not in (
                        errno.ENOBUFS,
                        errno.EAGAIN,
                    ):
                        raise RigError(f"cannot send on {self.bus.channel_info}: {exc}") from exc
                    time.sleep(0.001)
        return stop

    def _send_msg(self, msg: can.Message) -> None:
        for attempt in range(_SEND_ATTEMPTS):
            try:
                self.bus.send(msg, timeout=0.2)
                return
            except can.CanOperationError as exc:
                if attempt == _SEND_ATTEMPTS - 1:
                    raise RigError(f"cannot send on {self.bus.channel_info}: {exc}") from exc
                time.sleep(0.001)

    def recv(self, timeout: float) -> Frames:
        """Every frame queued now (waiting up to `timeout` for the first).

        Returns
        -------
        ids : ndarray of int64, shape (k,)
        extended : ndarray of bool, shape (k,)
            29-bit, remote or error frames (never the target's).
        dlc : ndarray of uint8, shape (k,)
        data : ndarray of uint8, shape (k, 8)
        """
        if self.sock is None:
            msgs: list[can.Message] = []
            msg = self.bus.recv(timeout=timeout)
            while msg is not None and len(msgs) < _BATCH:
                msgs.append(msg)
                msg = self.bus.recv(timeout=0)
            data = np.zeros((len(msgs), 8), dtype=np.uint8)
            for i, m in enumerate(msgs):
                data[i, : len(m.data)] = np.frombuffer(bytes(m.data)[:8], dtype=np.uint8)
            return (
                np.array([m.arbitration_id for m in msgs], dtype=np.int64),
                np.array(
                    [m.is_extended_id or m.is_remote_frame or m.is_error_frame for m in msgs],
                    dtype=bool,
                ),
                np.array([len(m.data) for m in msgs], dtype=np.uint8),
                data,
            )
        raw: NDArray[np.uint8] | None = None
        if self.mmsg is not None:
            try:
                raw = self.mmsg.recv(timeout)
            except OSError as exc:
                if not self._no_mmsg(exc):
                    raise RigError(f"cannot receive on {self.bus.channel_info}: {exc}") from exc
        if raw is None:
            raw = self._recv_each(self.sock, timeout)
        return _split_frames(raw)

    @staticmethod
    def _recv_each(sock: socket.socket, timeout: float) -> NDArray[np.uint8]:
        chunks: list[bytes] = []
        if select.select([sock], [], [], timeout)[0]:
            while len(chunks) < _BATCH:
                try:
                    chunks.append(sock.recv(_CAN_FRAME_BYTES, socket.MSG_DONTWAIT))
                except BlockingIOError:
                    break
        return np.frombuffer(
            b"".join(c for c in chunks if len(c) == _CAN_FRAME_BYTES), dtype=np.uint8
        ).reshape(-1, _CAN_FRAME_BYTES)


def _id_words(frame_id: int | NDArray[np.int64], k: int) -> NDArray[np.uint8]:
    """The first 4 bytes of `k` ``struct can_frame`` records (the id, little-endian):
    shape (k, 4), of one id or of an id per record."""
    ids = np.broadcast_to(np.asarray(frame_id, dtype=np.int64), (k,))
    return np.ascontiguousarray(ids, dtype="<u4").view(np.uint8).reshape(k, 4)


def _split_frames(raw: NDArray[np.uint8]) -> Frames:
    """``struct can_frame`` records (shape (k, 16)) -> ids, extended, dlc, data."""
    word = raw[:, 0:4].copy().view("<u4")[:, 0].astype(np.int64)
    flags = _CAN_EFF_FLAG | _CAN_RTR_FLAG | _CAN_ERR_FLAG
    return (word & 0x1FFFFFFF, (word & flags) != 0, raw[:, 4].copy(), raw[:, 8:16].copy())


class _Stream:
    """One target-to-host sample stream of a play (``RIG_RESPONSE``, ``RIG_FORCE``).

    Parameters
    ----------
    codec : protocol.Codec
    name : str
        The DBC message: frame SEQ k carries samples 2k and 2k+1 in signals
        ``<signal>0`` and ``<signal>1``.
    what : str
        What the errors call its frames.
    signal : str
        The sample signals' common prefix.
    pairs : int
        Frames of the play.
    """

    def __init__(self, codec: protocol.Codec, name: str, what: str, signal: str, pairs: int):
        self.name, self.what, self.signal, self.pairs = name, what, signal, pairs
        self.frame_id = codec.frame_id(name)
        self.layout = codec.layout(name)
        self.fields = ("SEQ", signal + "0", signal + "1")  # what a capture unpacks
        self.scale = codec.scale(name, signal + "0")
        self.raw = np.empty(2 * pairs)
        self.expected = 0  # next SEQ

    def physical(self, n: int) -> NDArray[np.float64]:
        """The first `n` samples in the DBC's physical unit, shape (n,)."""
        return np.asarray(self.raw[:n] * self.scale, dtype=np.float64)


# --------------------------------------------------------------------------
# the rig
# --------------------------------------------------------------------------


@dataclass(frozen=True)
class AxesPlay:
    """What :meth:`Rig.play_axes` captured, every axis of the same ticks.

    Attributes
    ----------
    positions_mm : ndarray, shape (n, N)
        Measured position of axis j (its ``RIG_RESPONSE_j``) in column j - 1, mm.
    accel_m_s2 : ndarray, shape (n, N), or None
        Axis j's remote sensor (``RIG_ACCEL_j``: the coupled specimen's
        spindle or beam-end acceleration at its corner), m/s^2, in the DBC's
        0.01 m/s^2 steps; None when the play did not record them.
    """

    positions_mm: NDArray[np.float64]
    accel_m_s2: NDArray[np.float64] | None = None


def _softnet_drops() -> int | None:
    """Frames this machine's kernel has dropped at a full receive backlog, all
    CPUs (the second column of ``/proc/net/softnet_stat``), or None."""
    try:
        with open(_SOFTNET_STAT, encoding="ascii") as f:
            return sum(int(line.split()[1], 16) for line in f if line.strip())
    except (OSError, ValueError, IndexError):
        return None


def _netdev_backlog() -> int | None:
    """``net.core.netdev_max_backlog`` (frames), or None where it is not to be read."""
    try:
        with open(_BACKLOG_SYSCTL, encoding="ascii") as f:
            return int(f.read().split()[0])
    except (OSError, ValueError, IndexError):
        return None


class Rig:
    """A rig target on a CAN bus, playing drives and capturing responses.

    Parameters
    ----------
    bus : can.BusABC
        An open python-can bus (see :func:`open_bus`). Closed by
        :meth:`close` only when `own_bus` is True.
    node : int, optional
        Target node id, 1..31 (default 1).
    timeout_s : float, optional
        How long without the expected frame before the target counts as
        silent or the stream as stalled, s. Default 2.
    window_samples : int, optional
        Flow-control window: drive samples sent but not answered yet. Default
        ``min(capacity - 64, 1024)``, and no more response frames than our
        socket's receive buffer holds (about 1 kB each): 416 samples with
        Linux's default 208 kB (doubled) buffer; and on SocketCAN no more
        frames in flight both ways (one per sample: half drive, half
        response) than the kernel's receive backlog
        (``net.core.netdev_max_backlog``) holds, less 64: 936 samples on a
        stock kernel. Past that backlog the kernel drops frames silently, and
        the target refuses the play with a drive-sequence fault.
    heartbeat_timeout_ms : int, optional
        Write the target's HEARTBEAT_TIMEOUT parameter. Default: leave the
        target's value (its plant file's, 100 ms by default), which is right
        for every host whose heartbeat the kernel sends.
    own_bus : bool, optional
        Close `bus` in :meth:`close`.

    Attributes
    ----------
    rate_hz : float
        Tick rate of the target, Hz (its RATE_HZ parameter).
    capacity : int
        Drive buffer capacity, samples.
    channel_info : str
        The bus's channel description, for messages.
    state : State or None
        The target's state in its latest status frame.
    heartbeat_by : str
        ``"kernel"`` (SocketCAN broadcast manager) or ``"thread"``
        (python-can's thread).
    on_progress : callable or None
        Called as ``on_progress(received, total)`` during every play that is
        not given its own `progress` callback (a progress bar).
    """

    def __init__(
        self,
        bus: can.BusABC,
        *,
        node: int = 1,
        timeout_s: float = 2.0,
        window_samples: int | None = None,
        heartbeat_timeout_ms: int | None = None,
        own_bus: bool = False,
    ) -> None:
        lo, hi = protocol.node_range()
        if not lo <= int(node) <= hi:
            raise InputError(f"node must be {lo}..{hi}, got {node}")
        self.bus = bus
        self.node = int(node)
        self.timeout_s = _checks.positive(timeout_s, "timeout_s")
        self._own_bus = own_bus
        self.codec = protocol.Codec(self.node)
        self._io = _FrameIO(bus)
        self._counters: dict[str, int] = {}
        self._heartbeat: Any = None
        self.heartbeat_by = ""
        self.on_progress: Progress | None = None
        #: After a play that failed or was interrupted: whether the target then
        #: confirmed it had stopped (None: no such stop yet).
        self.stop_confirmed: bool | None = None
        self.channel_info = str(getattr(bus, "channel_info", "CAN bus"))
        self.state: State | None = None
        self.faults = 0
        #: The latest status's FAULT_AXIS: the axis (1..4) whose fault started
        #: the safe ramp, 0 for none (protocol 3).
        self.fault_axis = 0
        self.ramping = False
        self._status_time = 0.0
        self._listening: tuple[str, ...] = ()
        self._drops0: int | None = None  # the kernel's backlog drops when the play began
        self._listen(_LISTEN)
        self._wait_status()
        self._start_heartbeat()
        self._resync()
        ver = int(self.read_param("PROTOCOL_VERSION"))
        if ver != protocol.protocol_version():
            raise RigError(
                f"target on {self.channel_info} node {self.node} speaks protocol version "
                f"{ver}; this host speaks {protocol.protocol_version()}"
            )
        self.rate_hz = float(self.read_param("RATE_HZ"))
        self.capacity = int(self.read_param("BUFFER_CAPACITY"))
        #: The target's axes (its AXES parameter, protocol 3).
        self.axes = int(self.read_param("AXES"))
        if heartbeat_timeout_ms is not None:
            self.write_param("HEARTBEAT_TIMEOUT", int(heartbeat_timeout_ms))
        if self.capacity <= 2 * _WINDOW_MARGIN:
            raise RigError(f"target buffer of {self.capacity} samples is too small")
        if window_samples is None:  # what the capacity and our socket's queue hold
            window_samples = min(self.capacity - _WINDOW_MARGIN, 1024)
            sock = getattr(bus, "socket", None)
            if isinstance(sock, socket.socket):  # ~1 kB of kernel memory per CAN frame
                rcvbuf = sock.getsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF)
                window_samples = min(window_samples, 2 * (rcvbuf // 2048))
                backlog = _netdev_backlog()
                if backlog is not None:
                    window_samples = min(window_samples, backlog - _BACKLOG_MARGIN)
                    if window_samples < _SMALL_WINDOW:
                        warnings.warn(
                            f"net.core.netdev_max_backlog is {backlog}: the flow-control window "
                            f"is {max(2, window_samples)} samples, too few for a steady play "
                            "(the target may underrun); raise it: sudo sysctl -w "
                            "net.core.netdev_max_backlog=2048",
                            RuntimeWarning,
                            stacklevel=2,
                        )
        self.window = max(2, min(int(window_samples), self.capacity - _WINDOW_MARGIN))

    # ---------------------------------------------------------------- set-up

    @classmethod
    def open(
        cls,
        interface: str | None = None,
        channel: str | None = None,
        *,
        node: int = 1,
        **kwargs: Any,
    ) -> Rig:
        """Open the bus (python-can conventions) and connect to node `node`.

        Parameters
        ----------
        interface, channel : str, optional
            See :func:`open_bus`.
        node : int, optional
            Target node id, 1..31.
        **kwargs
            Passed to :class:`Rig`.

        Returns
        -------
        Rig
        """
        lo, hi = protocol.node_range()
        if not lo <= int(node) <= hi:
            raise InputError(f"node must be {lo}..{hi}, got {node}")
        # Only this node's id slot (the node id is in the low 5 bits, see
        # can_dbc/PROTOCOL.md), as the target filters: on a bus shared by several
        # targets, decoding every node's stream would only cost time.
        bus = open_bus(
            interface,
            channel,
            can_filters=[{"can_id": int(node), "can_mask": 0x1F, "extended": False}],
        )
        try:
            return cls(bus, node=node, own_bus=True, **kwargs)
        except BaseException:
            bus.shutdown()
            raise

    def __enter__(self) -> Rig:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def close(self) -> None:
        """Leave the target IDLE (STOP/DISARM), stop the heartbeat, close an owned bus."""
        try:
            if self.state is State.RUNNING:  # a play cut short: wait for its ramp
                self._wait_not_running()
            if self.state in (State.ARMED, State.DONE):
                self.command(Command.STOP)
        except (can.CanError, OSError, RigError):
            pass
        finally:
            if self._heartbeat is not None:
                with contextlib.suppress(can.CanError, OSError):
                    self._heartbeat.stop()
                # python-can's thread task only flags its thread to stop: wait
                # for it, or it may send once more on the socket closed below.
                thread = getattr(self._heartbeat, "thread", None)
                if thread is not None and thread is not threading.current_thread():
                    thread.join(timeout=1.0)
                self._heartbeat = None
            if self._own_bus:
                self.bus.shutdown()

    # ---------------------------------------------------------------- frames

    def _frame(self, name: str, signals: dict[str, Any], *, scaling: bool = True) -> can.Message:
        ctr = (self._counters.get(name, -1) + 1) & 0x0F
        self._counters[name] = ctr
        fid, data = self.codec.encode(name, signals, counter=ctr, scaling=scaling)
        return can.Message(arbitration_id=fid, data=data, is_extended_id=False)

    def _listen(self, names: tuple[str, ...]) -> None:
        """Let only these messages of our node through (the bus's kernel filter)."""
        self._listening = names
        self.bus.set_filters(
            [
                {"can_id": self.codec.frame_id(n), "can_mask": 0x7FF, "extended": False}
                for n in names
            ]
        )

    def _send(self, msg: can.Message) -> None:
        for attempt in range(200):
            try:
                self.bus.send(msg, timeout=0.2)
                return
            except can.CanOperationError as exc:  # ENOBUFS on a real interface
                if attempt == 199:
                    raise RigError(f"cannot send on {self.channel_info}: {exc}") from exc
                time.sleep(0.001)

    def command(self, code: Command, drive_length: int = 0) -> None:
        """Send a RIG_COMMAND.

        Parameters
        ----------
        code : Command
            ARM, DISARM, START, STOP, ABORT or RESET.
        drive_length : int, optional
            START only: number of drive samples.
        """
        self._send(
            self._frame("RIG_COMMAND", {"CODE": int(code), "DRIVE_LENGTH": int(drive_length)})
        )

    def _recv(self, timeout: float) -> Decoded | None:
        """Receive and decode one target frame; update the status fields."""
        msg = self.bus.recv(timeout=timeout)
        if msg is None:
            return None
        return self._decode(msg)

    def _decode(self, msg: can.Message) -> Decoded:
        """Check and decode one frame; a RIG_STATUS updates the status fields."""
        d = self.codec.decode(msg.arbitration_id, bytes(msg.data), extended=msg.is_extended_id)
        if d.ok and d.name == "RIG_STATUS":
            # how long it waited in our socket (its receive time is the kernel's)
            age_s = time.time() - msg.timestamp if msg.timestamp else 0.0
            self._status(d, age_s)
        return d

    def _status(self, d: Decoded, age_s: float = 0.0) -> None:
        """Take a decoded RIG_STATUS received `age_s` seconds ago."""
        s = d.signals
        self.state = State(s["STATE"]) if s["STATE"] in State._value2member_map_ else None
        self.faults = s["FAULTS"]
        self.fault_axis = s.get("FAULT_AXIS", 0)
        self.ramping = bool(s["RAMPING"])
        self._status_time = time.monotonic() - max(0.0, age_s)

    def _wait(
        self, accept: Callable[[Decoded], bool], what: str, timeout_s: float | None = None
    ) -> dict[str, int]:
        limit = timeout_s or self.timeout_s
        deadline = time.monotonic() + limit
        while True:
            left = deadline - time.monotonic()
            if left <= 0:
                raise NoTargetError(
                    f"no target answering on {self.channel_info} node {self.node}: "
                    f"{what} not seen within {limit:g} s"
                )
            got = self._recv(min(left, 0.1))
            if got is not None and got.ok and accept(got):
                return got.signals

    def _wait_status(
        self,
        states: tuple[State, ...] | None = None,
        what: str | None = None,
        *,
        or_fault: bool = False,
    ) -> dict[str, int]:
        """The next status in one of `states` with no ramp (any status when
        None); with `or_fault`, a FAULT status too, ramping or not."""
        if states is None:
            return self._wait(lambda d: d.name == "RIG_STATUS", what or "RIG_STATUS")
        what = what or "state " + "/".join(s.name for s in states)
        return self._wait(
            lambda d: (
                d.name == "RIG_STATUS"
                and (
                    (d.signals["STATE"] in states and not d.signals["RAMPING"])
                    or (or_fault and d.signals["STATE"] == State.FAULT)
                )
            ),
            what,
        )

    def _state_is(self, states: tuple[State, ...]) -> bool:
        """True when the last status decoded, received at most two status
        periods ago (by the kernel's receive time, so not one that waited in a
        full socket), shows one of `states` and no ramp. IDLE and DONE change
        only on a host command (or the target's shutdown), and the target
        sends a status at once on every change of state, so such a status is
        the state now and a play need not wait up to a period for the next."""
        fresh = time.monotonic() - self._status_time < 2 * protocol.cycle_time_s("RIG_STATUS")
        return fresh and self.state in states and not self.ramping

    def _start_heartbeat(self) -> None:
        frames = [self._frame("RIG_HEARTBEAT", {}) for _ in range(16)]
        period = protocol.cycle_time_s("RIG_HEARTBEAT")
        try:
            task = self.bus.send_periodic(frames, period)
            kernel = type(task).__module__.startswith("can.interfaces.socketcan")
            self._heartbeat, self.heartbeat_by = task, "kernel" if kernel else "thread"
            return
        except (can.CanError, OSError, NotImplementedError):
            pass  # e.g. no can-bcm kernel module: fall back to python-can's thread
        try:
            self._heartbeat = can.broadcastmanager.ThreadBasedCyclicSendTask(
                self.bus, threading.Lock(), frames, period
            )
            self.heartbeat_by = "thread"
        except (can.CanError, OSError) as exc:
            raise RigError(f"cannot start the heartbeat on {self.channel_info}: {exc}") from exc

    def _resync(self) -> None:
        """Bring the target to IDLE and resynchronise its alive counters."""
        deadline = time.monotonic() + 3 * self.timeout_s
        while True:
            st = self._wait_status()
            state = st["STATE"]
            if state == State.IDLE:
                break
            if state == State.RUNNING and not st["RAMPING"]:
                raise RigError(
                    f"target on {self.channel_info} node {self.node} is RUNNING "
                    "(another host session?); stop it first"
                )
            if not st["RAMPING"]:
                self.command(Command.RESET if state in (State.DONE, State.FAULT) else Command.STOP)
            if time.monotonic() > deadline:
                name = State(state).name if state in State._value2member_map_ else state
                raise NoTargetError(
                    f"target on {self.channel_info} node {self.node} does not return to IDLE "
                    f"(state {name})"
                )
            time.sleep(0.02)
        self.command(Command.RESET)  # RESET in IDLE only resynchronises the counters
        self._wait_status((State.IDLE,))

    # ---------------------------------------------------------------- parameters

    def _param(self, op: Op, name: str, value: int, axis: int = 1) -> float:
        ids = protocol.param_ids()
        if name not in ids:
            raise InputError(f"unknown target parameter {name!r}; known: {', '.join(ids)}")
        if (
            isinstance(axis, bool)
            or not isinstance(axis, int)
            or not 1 <= axis <= getattr(self, "axes", protocol.AXES_MAX)
        ):
            raise InputError(
                f"axis must be 1..{getattr(self, 'axes', protocol.AXES_MAX)} "
                f"(the target's axes), got {axis!r}"
            )
        pid = ids[name]
        self._drain()
        ack: dict[str, int] = {}
        for attempt in range(PARAM_ATTEMPTS):  # reads and writes are idempotent
            self._send(
                self._frame(
                    "RIG_PARAM_REQUEST",
                    {"OP": int(op), "PARAM_ID": pid, "AXIS": axis - 1, name: value},
                    scaling=False,
                )
            )
            try:
                ack = self._wait(
                    lambda d: (
                        d.name == "RIG_PARAM_ACK"
                        and d.signals["PARAM_ID"] == pid
                        and d.signals["OP"] == op
                        and d.signals["AXIS"] == axis - 1
                    ),
                    f"RIG_PARAM_ACK for {name}",
                )
                break
            except NoTargetError as exc:
                if attempt == PARAM_ATTEMPTS - 1:
                    raise NoTargetError(f"{exc} ({PARAM_ATTEMPTS} requests)") from None
        result = ack["RESULT"]
        if result != ParamResult.OK:
            why = ParamResult(result).name if result in ParamResult._value2member_map_ else result
            where = f" of axis {axis}" if axis != 1 else ""
            raise RigError(
                f"target refused {'writing' if op == Op.WRITE else 'reading'} {name}{where}: {why}"
            )
        return float(ack[name]) * self.codec.scale("RIG_PARAM_ACK", name)

    def read_param(self, name: str, *, axis: int = 1) -> float:
        """Read a target parameter (physical units of the DBC).

        Parameters
        ----------
        name : str
            Any parameter of the DBC's ``RIG_PARAM_REQUEST`` multiplexer, e.g.
            ``"RATE_HZ"``, ``"KP"``, ``"BUFFER_CAPACITY"``,
            ``"HEARTBEAT_TIMEOUT"``.
        axis : int, optional
            1..:attr:`axes`: the axis of a per-axis parameter (PROTOCOL.md
            marks them), default 1; a shared parameter takes 1.

        Returns
        -------
        float

        Raises
        ------
        InputError
            `name` is not a parameter of the protocol.
        """
        return self._param(Op.READ, name, 0, axis)

    def write_param(self, name: str, value: float, *, axis: int = 1) -> float:
        """Write a target parameter; return the value in effect.

        Parameters
        ----------
        name : str
            See :meth:`read_param`.
        value : float
            In the DBC's physical unit of the parameter.
        axis : int, optional
            See :meth:`read_param`.

        Returns
        -------
        float
            The value in effect after the write.

        Raises
        ------
        RigError
            The target refused it (e.g. OUT_OF_RANGE, BUSY).
        """
        if name not in protocol.param_ids():
            raise InputError(
                f"unknown target parameter {name!r}; known: {', '.join(protocol.param_ids())}"
            )
        raw = int(round(value / self.codec.scale("RIG_PARAM_REQUEST", name)))
        return self._param(Op.WRITE, name, raw, axis)

    def counters(self) -> dict[str, int]:
        """The target's counters: one complete set of ``RIG_COUNTERS`` pages.

        Listens to ``RIG_COUNTERS`` (left out of the filter otherwise) until
        every page a target of :attr:`axes` axes sends has arrived
        (:func:`ilcrig.protocol.counter_pages`); the target sends them all
        every 50 ms.

        Returns
        -------
        dict of str to int
            Every signal of the pages, raw: the fault counters (CRC_ERRORS,
            ..., LATE_TICKS: real-time ticks that started more than one period
            late), monotonic since the target started and mod 65536, so take
            differences; and WORST_LATENESS_US, the worst lateness of a
            real-time tick since the target started, us (0 in free-run).

        Raises
        ------
        NoTargetError
            Not every page within :attr:`timeout_s`.
        """
        names = {n for page in protocol.counter_pages(self.axes).values() for n in page}
        out: dict[str, int] = {}

        def complete(d: Decoded) -> bool:
            if d.name == "RIG_COUNTERS":
                out.update({k: v for k, v in d.signals.items() if k in names})
            return names <= out.keys()

        listening = self._listening
        self._listen((*listening, "RIG_COUNTERS"))
        try:
            self._wait(complete, "every RIG_COUNTERS page")
        finally:
            self._listen(listening)
        return {n: out[n] for n in sorted(names)}

    # ---------------------------------------------------------------- play

    def __call__(self, drive: ArrayLike) -> NDArray[np.float64]:
        """The plant callable: play `drive` and return the response (see :meth:`play`).

        Parameters
        ----------
        drive : array_like, shape (n,)
            Drive, mm, at :attr:`rate_hz`.

        Returns
        -------
        ndarray, shape (n,)
            Measured displacement, mm.
        """
        return self.play(drive)

    def play(self, drive: ArrayLike, *, progress: Progress | None = None) -> NDArray[np.float64]:
        """Play a drive and capture the measured response.

        Parameters
        ----------
        drive : array_like, shape (n,)
            Drive (position reference), mm, at :attr:`rate_hz`, within the
            wire range of ``RIG_DRIVE`` (+-327.67 mm).
        progress : callable, optional
            Called as ``progress(received, n)`` with the number of response
            samples received so far. Default :attr:`on_progress`.

        Returns
        -------
        ndarray, shape (n,)
            Measured displacement, mm.

        Raises
        ------
        CaptureError
            Lost, duplicated, out-of-order or corrupted response frame, or a
            stalled stream; the message names the sample.
        TargetFaultError
            The target went to FAULT; the message names the causes and the sample.
        NoTargetError
            The target stopped answering.
        InputError
            The drive is not finite or exceeds the wire range.
        """
        u = _checks.signal(drive, "drive")
        return self._play(u[:, None], progress)[0].physical(u.size)

    def play_with_force(
        self, drive: ArrayLike, *, progress: Progress | None = None
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Play a drive and capture the response and the load cell's force.

        The target sends a ``RIG_FORCE`` frame (``STREAM_FORCE`` on for this
        play) after every response frame; each is checked like the response
        (CRC, DLC, SEQ) and a capture with one missing is refused.

        Parameters
        ----------
        drive : array_like, shape (n,)
            As for :meth:`play`.
        progress : callable, optional
            As for :meth:`play`.

        Returns
        -------
        displacement : ndarray, shape (n,)
            Measured displacement, mm.
        force : ndarray, shape (n,)
            The load cell's reading of the same ticks, N (in the DBC's steps
            of ``RIG_FORCE``), positive in compression.

        Raises
        ------
        RigError
            The target's plant has no load cell (``STREAM_FORCE`` refused).
        CaptureError, TargetFaultError, NoTargetError, InputError
            As for :meth:`play`.
        """
        u = _checks.signal(drive, "drive")
        streams = self._play(u[:, None], progress, force=True)
        return streams[0].physical(u.size), streams[1].physical(u.size)

    def play_axes(
        self, drive: ArrayLike, *, accel: bool = False, progress: Progress | None = None
    ) -> AxesPlay:
        """Play a drive of every axis of the target together (protocol 3).

        For every SEQ k the host sends the axes' drive frames SEQ k, axis 1
        first (``RIG_DRIVE``, ``RIG_DRIVE_2``, ...), each stream with its own
        alive counter; flow control takes as its credit the least response
        samples received over the axes. Every axis's ``RIG_RESPONSE_a`` (and,
        with `accel`, its ``RIG_ACCEL_a``) is checked as :meth:`play` checks
        the response: a lost, duplicated, reordered or corrupt frame of any
        stream refuses the capture, naming the stream and the sample. On one
        axis it is :meth:`play` (the same frames).

        Parameters
        ----------
        drive : array_like, shape (n, N)
            Drive (position reference) of axis j in column j - 1, mm, at
            :attr:`rate_hz`, within the wire range (+-327.67 mm); N must be
            :attr:`axes`.
        accel : bool, optional
            Also record every axis's remote sensor: ``STREAM_ACCEL`` is
            written 1 before ARM and 0 after the play.
        progress : callable, optional
            As for :meth:`play` (the samples every stream has delivered).

        Returns
        -------
        AxesPlay
            ``positions_mm`` (n, N) and ``accel_m_s2`` (n, N) or None.

        Raises
        ------
        InputError
            The drive is not (n, :attr:`axes`), not finite, or beyond the wire range.
        RigError
            `accel` and the target has no remote sensors (``STREAM_ACCEL``
            answered UNSUPPORTED).
        CaptureError, TargetFaultError, NoTargetError
            As for :meth:`play`; a FAULT names its ``FAULT_AXIS`` and, on a
            target of 2 axes or more, its ``FAULTS_EXT`` causes.
        """
        u = _checks.real_array(drive, "drive")
        if u.ndim != 2 or u.shape[0] < 1:
            raise InputError(f"drive must be (n, N) with n >= 1, got shape {u.shape}")
        if u.shape[1] != self.axes:
            raise InputError(
                f"drive has {u.shape[1]} axes (columns); the target on {self.channel_info} "
                f"node {self.node} has {self.axes} (its AXES)"
            )
        if u.shape[0] > _checks.MAX_SAMPLES:
            raise InputError(
                f"drive has {u.shape[0]} samples; at most {_checks.MAX_SAMPLES} are supported"
            )
        if not isinstance(accel, bool):
            raise InputTypeError(f"accel must be True or False, got {accel!r}")
        streams = self._play(u, progress, accel=accel)
        n, axes = u.shape
        pos = np.column_stack([s.physical(n) for s in streams[:axes]])
        acc = np.column_stack([s.physical(n) for s in streams[axes:]]) if accel else None
        return AxesPlay(pos, acc)

    def _drive_frames(self, u: NDArray[np.float64]) -> tuple[NDArray[np.int64], NDArray[np.uint8]]:
        """The drive frames of every axis, interleaved SEQ by SEQ (axis 1 first).

        Parameters
        ----------
        u : ndarray, shape (n, N)
            Drive, mm.

        Returns
        -------
        ids : ndarray of int64, shape (N * ceil(n / 2),)
            Row i's bus id.
        frames : ndarray of uint8, shape (N * ceil(n / 2), 8)
            Row N k + a - 1: axis a's frame SEQ k, with its own alive counter.
        """
        n, axes = u.shape
        sig = self.codec.messages["RIG_DRIVE"].get_signal_by_name("SAMPLE0")
        scale = float(sig.scale)
        counts = np.round(u / scale)
        assert sig.minimum is not None and sig.maximum is not None  # the DBC gives both
        lo, hi = float(sig.minimum) / scale, float(sig.maximum) / scale
        bad = np.argwhere((counts < lo - 0.5) | (counts > hi + 0.5))
        if bad.size:
            i, a = (int(v) for v in bad[0])
            raise InputError(
                f"drive sample {i}{f' of axis {a + 1}' if axes > 1 else ''} ({u[i, a]:g} mm) "
                f"is outside the wire range {sig.minimum:g}..{sig.maximum:g} mm"
            )
        raw = np.clip(counts, lo, hi).astype(np.int64)
        if n % 2:
            raw = np.vstack([raw, raw[-1:]])
        pairs = raw.reshape(-1, 2, axes)
        k = np.arange(pairs.shape[0], dtype=np.int64)
        names = [protocol.axis_message("RIG_DRIVE", a) for a in range(1, axes + 1)]
        blocks = []
        for a, name in enumerate(names):
            c0 = self._counters.get(name, -1) + 1
            blocks.append(
                self.codec.encode_batch(
                    name, {"SEQ": k, "SAMPLE0": pairs[:, 0, a], "SAMPLE1": pairs[:, 1, a]}, c0 + k
                )
            )
            self._counters[name] = int((c0 + k[-1]) & 0x0F)
        ids = np.tile(np.array([self.codec.frame_id(m) for m in names], dtype=np.int64), k.size)
        return ids, np.stack(blocks, axis=1).reshape(k.size * axes, -1)

    def _streams(self, pairs: int, axes: int, *, force: bool, accel: bool) -> list[_Stream]:
        """The target's streams of a play: every axis's response, then the
        force (axis 1's), then every axis's remote sensor. One axis's keep
        their words ("response frame lost"); several axes' are named by their
        DBC message ("RIG_RESPONSE_3 frame lost")."""

        def per_axis(stream: str, word: str, signal: str) -> list[_Stream]:
            names = [protocol.axis_message(stream, a) for a in range(1, axes + 1)]
            return [_Stream(self.codec, m, m if axes > 1 else word, signal, pairs) for m in names]

        out = per_axis("RIG_RESPONSE", "response", "POSITION")
        if force:
            out.append(_Stream(self.codec, "RIG_FORCE", "force", "FORCE", pairs))
        if accel:
            out += per_axis("RIG_ACCEL", "acceleration", "ACCEL")
        return out

    def _play(
        self,
        u: NDArray[np.float64],
        progress: Progress | None,
        *,
        force: bool = False,
        accel: bool = False,
    ) -> list[_Stream]:
        """Play drive `u` (shape (n, N), mm) on the N axes: the one sequence of
        every play (PROTOCOL.md "Sequence of a play"); returns the captured
        streams (:meth:`_streams`' order)."""
        n, axes = u.shape
        streams = self._streams((n + 1) // 2, axes, force=force, accel=accel)
        credit = streams[:axes]  # the responses: the flow-control credit
        extra = tuple(s.name for s in streams if s.name not in _LISTEN)
        try:
            ids, frames = self._drive_frames(u)
            report = progress if progress is not None else self.on_progress
            self._drops0 = _softnet_drops()  # before the preload, the largest burst
            if extra:
                self._listen((*_LISTEN, *extra))
            try:
                self._arm(lambda: self._stream_on("STREAM_ACCEL") if accel else None)
                if force:  # ARMED: the write is taken (IDLE and ARMED only)
                    self._stream_on("STREAM_FORCE")
                ahead = self._window_frames(len(streams))
                sent = self._io.send(ids, frames, 0, min(len(frames), ahead * axes))
                self.command(Command.START, n)
                self._stream(ids, frames, sent, n, streams, credit, report)
                if not self._state_is((State.DONE,)):  # its status came with the last frames
                    st = self._wait_status(
                        (State.DONE,), "state DONE after the last sample", or_fault=True
                    )
                    if st["STATE"] == State.FAULT:  # a limit or fault at the last samples
                        raise TargetFaultError(self._fault_message(n, n))
                self.command(Command.STOP)
                self._wait_status((State.IDLE,), "state IDLE after STOP")
            except BaseException:
                self._stop_safely()
                raise
            for on, param in ((force, "STREAM_FORCE"), (accel, "STREAM_ACCEL")):
                if on:  # the bus carries no frames nobody reads
                    self.write_param(param, 0)
        finally:
            if extra:
                self._listen(_LISTEN)
        return streams

    def _window_frames(self, per_seq: int) -> int:
        """Drive frames of each axis ahead of the response: the target sends
        `per_seq` frames per SEQ (the axes' responses, the force, the remote
        sensors), so the frames queued for us stay within the socket's buffer
        (``window / 2`` for one response stream)."""
        return max(1, self.window // (2 * per_seq))

    def _stream_on(self, param: str) -> None:
        """Write an optional stream's parameter (STREAM_FORCE, STREAM_ACCEL) 1;
        a target without the sensor is one clear RigError."""
        try:
            self.write_param(param, 1)
        except RigError as exc:
            if "UNSUPPORTED" in str(exc):
                raise RigError(
                    f"target on {self.channel_info} node {self.node} {_NO_SENSOR[param]}"
                ) from None
            raise

    def _drain(self) -> None:
        """Drop whatever is queued, keeping only the newest status.

        Frames pile up in the socket while the host computes (a fit, an ILC
        update); decoding each of them would take longer than a request's
        timeout on a slow host, so they are read raw and only the last
        RIG_STATUS is decoded.
        """
        status_id = self.codec.frame_id("RIG_STATUS")
        last_status = None
        while True:
            msg = self.bus.recv(timeout=0)
            if msg is None:
                break
            if msg.arbitration_id == status_id:
                last_status = msg
        if last_status is not None:
            self._decode(last_status)

    def _arm(self, before: Callable[[], Any] | None = None) -> None:
        """Bring the target to ARMED (RESET first if it is DONE or FAULT);
        `before` runs in IDLE, just before the ARM command."""
        self._drain()
        if not self._state_is((State.IDLE,)):
            st = self._wait_status()
            if st["STATE"] in (State.DONE, State.FAULT):
                self._resync()
        if before is not None:
            before()
        self._drain()
        self.command(Command.ARM)
        self._wait_status((State.ARMED,))
        self._drain()

    def _stream(
        self,
        drive_ids: NDArray[np.int64],
        frames: NDArray[np.uint8],
        sent: int,
        n: int,
        streams: list[_Stream],
        credit: list[_Stream],
        progress: Progress | None,
    ) -> None:
        """Keep the drive window full and capture the streams, a batch at a time.

        The stream frames of a batch (the axes' responses, and the force or
        remote sensors interleaved with them) are checked and stored with one
        vectorised pass per stream (CRC, DLC, SEQ); anything else in it (a
        status) is decoded frame by frame, in the order the frames arrived,
        and a FAULT status refuses the capture at the sample the stream frames
        before it reached. `frames` interleaves the N axes' drive frames SEQ
        by SEQ; the credit is the least response SEQ received over `credit`
        (one stream per axis).
        """
        nframes, axes = len(frames), len(credit)
        ahead = self._window_frames(len(streams))
        pairs = nframes // axes
        last_frame_time = time.monotonic()
        while any(s.expected < pairs for s in streams):
            room = min(nframes, (min(s.expected for s in credit) + ahead) * axes)
            if sent < room:
                sent = self._io.send(drive_ids, frames, sent, room)
            ids, ext, dlc, data = self._io.recv(0.05)
            now = time.monotonic()
            which = [~ext & (ids == st.frame_id) for st in streams]
            in_stream = which[0] if len(which) == 1 else np.logical_or.reduce(which)
            # the other frames (statuses) in the order they came: a FAULT ends
            # the batch, after the stream frames that came before it
            end, fault = ids.size, False
            for i in np.flatnonzero(~in_stream).tolist():
                d = self.codec.decode(int(ids[i]), bytes(data[i, : dlc[i]]), extended=bool(ext[i]))
                if d.ok and d.name == "RIG_STATUS":
                    self._status(d)
                    if d.signals["STATE"] == State.FAULT:
                        end, fault = i, True
                        break
            got_response = False
            for st, mine in zip(streams, which, strict=True):
                sel = np.flatnonzero(mine[:end])
                if sel.size:
                    self._take(st, data[sel], dlc[sel])
                    got_response = True
            if fault:
                raise TargetFaultError(self._fault_message(2 * min(s.expected for s in credit), n))
            if got_response:
                last_frame_time = now
                if progress is not None:
                    progress(min(2 * min(s.expected for s in streams), n), n)
            elif now - last_frame_time > self.timeout_s:
                lag = min(streams, key=lambda s: s.expected)
                self._stalled(
                    2 * lag.expected, now - last_frame_time, lag.name if axes > 1 else "response"
                )

    def _fault_message(self, sample: int, n: int) -> str:
        """What a FAULT during a play says: the causes, the FAULT_AXIS, and on a
        target of 2 axes or more the FAULTS_EXT causes (RIG_COUNTERS page 5)."""
        causes = protocol.fault_names(self.faults)
        if self.fault_axis:
            causes += f"; FAULT_AXIS {self.fault_axis}"
        if self.axes > 1:
            try:
                ext = protocol.fault_names(self.counters()["FAULTS_EXT"], extended=True)
            except RigError:
                ext = "not read (no RIG_COUNTERS page 5)"
            causes += f"; FAULTS_EXT {ext}"
        return (
            f"target on {self.channel_info} node {self.node} went to FAULT ({causes}) at "
            f"sample {sample} of {n}; capture refused{self._kernel_drops()}"
        )

    def _take(self, st: _Stream, data: NDArray[np.uint8], dlc: NDArray[np.uint8]) -> None:
        """Check and store a run of frames of stream `st` (advances ``st.expected``)."""
        k = int(data.shape[0])
        layout = st.layout
        expected = st.expected
        payload = data[:, : layout.length]
        v = layout.unpack(payload, st.fields)
        seq = v["SEQ"]
        bad_dlc = dlc != layout.length
        bad_crc = protocol.frame_crc_batch(st.frame_id, payload) != payload[:, 0]
        wrong = bad_dlc | bad_crc | (seq != np.arange(expected, expected + k))
        if np.any(wrong):
            i = int(np.argmax(wrong))
            self._take(st, data[:i], dlc[:i])
            if bad_dlc[i]:
                raise CaptureError(
                    f"{st.what} frame with a {FrameError.BAD_DLC.value} where SEQ {expected + i} "
                    f"(samples {2 * (expected + i)}-{2 * (expected + i) + 1}) was expected; "
                    "capture refused"
                )
            expected = st.expected
            if bad_crc[i]:
                raise CaptureError(
                    f"{st.what} frame with a {FrameError.BAD_CRC.value} where SEQ {expected} "
                    f"(samples {2 * expected}-{2 * expected + 1}) was expected; capture refused"
                )
            later = seq[i + 1 :][~(bad_crc | bad_dlc)[i + 1 :]]
            self._sequence_error(
                int(seq[i]), expected, arrived_later=bool(np.any(later == expected)), stream=st
            )
        if expected + k > st.pairs:
            raise CaptureError(
                f"{st.what} frame SEQ {st.pairs} after the drive's last frame (SEQ "
                f"{st.pairs - 1}); capture refused"
            )
        st.raw[2 * expected : 2 * (expected + k) : 2] = v[st.signal + "0"]
        st.raw[2 * expected + 1 : 2 * (expected + k) : 2] = v[st.signal + "1"]
        st.expected = expected + k

    def _kernel_drops(self) -> str:
        """``"; the kernel dropped N ..."`` when this machine's kernel dropped
        received frames at a full backlog since the play began, else ``""``."""
        drops = _softnet_drops()
        if drops is None or self._drops0 is None or drops <= self._drops0:
            return ""
        return (
            f"; the kernel dropped {drops - self._drops0} received frames during the play "
            f"(all interfaces; net.core.netdev_max_backlog = {_netdev_backlog()})"
        )

    def _sequence_error(
        self, seq: int, expected: int, *, arrived_later: bool, stream: _Stream
    ) -> NoReturn:
        samples = f"samples {2 * expected}-{2 * expected + 1}"
        what = stream.what
        if seq < expected:
            how = "duplicated" if seq == expected - 1 else "out of order"
            raise CaptureError(
                f"{what} frame SEQ {seq} {how}: it arrived after SEQ {expected - 1} "
                f"(at {samples}); capture refused"
            )
        # seq > expected: is the missing frame only late (reordered) or lost?
        deadline = time.monotonic() + (0.0 if arrived_later else min(0.5, self.timeout_s))
        if arrived_later:
            raise CaptureError(
                f"{what} frames out of order: SEQ {expected} ({samples}) arrived after "
                f"SEQ {seq}; capture refused"
            )
        while time.monotonic() < deadline:
            got = self._recv(0.05)
            if (
                got is not None
                and got.name == stream.name
                and got.ok
                and (got.signals["SEQ"] == expected)
            ):
                raise CaptureError(
                    f"{what} frames out of order: SEQ {expected} ({samples}) arrived after "
                    f"SEQ {seq}; capture refused"
                )
        lost = seq - expected
        raise CaptureError(
            f"{what} frame{'s' if lost > 1 else ''} lost: SEQ {expected}"
            f"{f'-{seq - 1}' if lost > 1 else ''} ({samples}"
            f"{'' if lost == 1 else ' onwards'}) never arrived, SEQ {seq} came next; "
            f"capture refused{self._kernel_drops()}"
        )

    def _stalled(self, sample: int, silent_s: float, what: str = "response") -> None:
        # alive: it still sends its status (every 50 ms); ten periods of silence
        # mean the target is gone, not just its response stream
        alive = time.monotonic() - self._status_time < 10 * protocol.cycle_time_s("RIG_STATUS")
        if alive:
            state = self.state.name if self.state is not None else "an unknown state"
            raise CaptureError(
                f"{what} stream stalled at sample {sample}: no {what} frame for "
                f"{silent_s:.1f} s while the target reports {state}; capture refused"
                f"{self._kernel_drops()}"
            )
        raise NoTargetError(
            f"target on {self.channel_info} node {self.node} stopped answering at sample "
            f"{sample} (no frame for {silent_s:.1f} s); capture refused"
        )

    def _wait_not_running(self) -> bool:
        """Wait for a status that is neither RUNNING nor ramping: True when one came.

        Up to two timeouts, and at least :data:`STOP_CONFIRM_S`: the safe ramp
        to a hold takes its time, and a user who pressed Ctrl-C wants to know."""
        deadline = time.monotonic() + max(2 * self.timeout_s, STOP_CONFIRM_S)
        while time.monotonic() < deadline:
            got = self._recv(0.05)
            if (
                got is not None
                and got.ok
                and got.name == "RIG_STATUS"
                and not got.signals["RAMPING"]
                and got.signals["STATE"] != State.RUNNING
            ):
                return True
        return False

    def _stop_safely(self) -> None:
        """STOP (the target ramps to a hold); best effort, never raises.

        Sets :attr:`stop_confirmed`: whether the target's status then said it
        was no longer running."""
        self.stop_confirmed = False
        try:
            self.command(Command.STOP)
            self.stop_confirmed = self._wait_not_running()
        except Exception:  # noqa: BLE001 - already failing; keep the first error
            pass
