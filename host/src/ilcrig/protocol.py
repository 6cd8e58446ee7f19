"""The rig protocol, derived from ``rig.dbc``: ids, enums, CRC, encode and decode.

``can_dbc/rig.dbc`` is the single source of truth for every frame; this module
is the host's only reader of it, and every protocol number the host uses comes
from here: the command, op, result and state enums from the DBC's value
tables, the parameter ids from the multiplexer of ``RIG_PARAM_REQUEST``, the
protocol version from the DBC's ``VERSION`` string, the heartbeat and status
periods from its ``GenMsgCycleTime`` attributes, the message directions from
its senders. The one thing cantools does not do is the E2E CRC-8 (SAE J1850),
computed here (:func:`frame_crc`) over the 11-bit id as two big-endian bytes
and the payload bytes 1 .. DLC-1, and stored in byte 0.

Node N uses the DBC's (node 1) ids plus N - 1 (``can_dbc/PROTOCOL.md``).

No CAN I/O here: :class:`Codec` turns signal values into frame bytes and frame
bytes into a :class:`Decoded` result; :mod:`ilcrig.session` sends and receives.
"""

from __future__ import annotations

import enum
import functools
import importlib.resources
import math
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import cantools
import numpy as np
from cantools.database.can import Database, Message
from numpy.typing import NDArray

from ilcrig import _files
from ilcrig.errors import InputError, RigError

__all__ = [
    "FAULT_BITS",
    "Codec",
    "Command",
    "Decoded",
    "FrameError",
    "Layout",
    "Op",
    "ParamResult",
    "State",
    "axis_message",
    "counter_pages",
    "crc8",
    "cycle_time_s",
    "dbc_path",
    "fault_names",
    "frame_crc",
    "frame_crc_batch",
    "host_messages",
    "load_database",
    "node_range",
    "param_ids",
    "param_range",
    "protocol_version",
    "target_messages",
]


# --------------------------------------------------------------------------
# the database
# --------------------------------------------------------------------------


def dbc_path() -> Path:
    """Path of ``rig.dbc``.

    An installed ilcrig carries it as package data (``ilcrig/data/rig.dbc``,
    copied from the repository's single ``can_dbc/rig.dbc`` by the build step
    in host/setup.py). An editable install of the checkout uses
    ``can_dbc/rig.dbc`` itself.

    Returns
    -------
    pathlib.Path

    Raises
    ------
    RigError
        Neither exists (a broken installation).
    """
    packaged = Path(str(importlib.resources.files("ilcrig") / "data" / "rig.dbc"))
    if packaged.is_file():
        return packaged
    root = _files.checkout()
    if root is not None and (root / "can_dbc" / "rig.dbc").is_file():
        return root / "can_dbc" / "rig.dbc"
    raise RigError(f"rig.dbc is missing: neither {packaged} nor a checkout's can_dbc/rig.dbc")


@functools.lru_cache(maxsize=1)
def load_database() -> Database:
    """Load ``rig.dbc`` once and check the layout this module relies on.

    Returns
    -------
    cantools.database.can.Database

    Raises
    ------
    RigError
        If a message lacks the CRC (bits 0-7) / COUNTER (bits 8-11) header.
    """
    db = cantools.database.load_file(str(dbc_path()))
    assert isinstance(db, Database)
    for m in db.messages:
        crc, ctr = m.get_signal_by_name("CRC"), m.get_signal_by_name("COUNTER")
        if (crc.start, crc.length, ctr.start, ctr.length) != (0, 8, 8, 4) or (
            crc.byte_order != "little_endian"
        ):
            raise RigError(
                f"{dbc_path()}: {m.name} does not carry CRC in byte 0 and COUNTER in bits 8-11"
            )
    return db


def _message(name: str) -> Message:
    return load_database().get_message_by_name(name)


def _choices(message: str, signal: str) -> dict[str, int]:
    """The value table of `signal` in `message`: name -> value."""
    sig = _message(message).get_signal_by_name(signal)
    if not sig.choices:
        raise RigError(f"{dbc_path()}: {message}.{signal} has no value table")
    return {str(name): int(value) for value, name in sig.choices.items()}


def _enum_values(
    cls_name: str, message: str, signal: str, names: tuple[str, ...]
) -> dict[str, int]:
    table = _choices(message, signal)
    if set(table) != set(names):
        raise RigError(
            f"{dbc_path()}: the value table of {message}.{signal} is {sorted(table)}; "
            f"this host's {cls_name} knows {sorted(names)}"
        )
    return {n: table[n] for n in names}


_STATE = _enum_values("State", "RIG_STATUS", "STATE", ("IDLE", "ARMED", "RUNNING", "DONE", "FAULT"))
_COMMAND = _enum_values(
    "Command", "RIG_COMMAND", "CODE", ("ARM", "DISARM", "START", "STOP", "ABORT", "RESET")
)
_OP = _enum_values("Op", "RIG_PARAM_REQUEST", "OP", ("WRITE", "READ"))
_RESULT = _enum_values(
    "ParamResult",
    "RIG_PARAM_ACK",
    "RESULT",
    (
        "OK",
        "UNKNOWN_PARAM",
        "OUT_OF_RANGE",
        "READ_ONLY",
        "BUSY",
        "UNSUPPORTED",
        "BAD_OP",
        "BAD_AXIS",
    ),
)


class State(enum.IntEnum):
    """Target state (``RIG_STATUS.STATE``); values from the DBC's value table."""

    IDLE = _STATE["IDLE"]
    ARMED = _STATE["ARMED"]
    RUNNING = _STATE["RUNNING"]
    DONE = _STATE["DONE"]
    FAULT = _STATE["FAULT"]


class Command(enum.IntEnum):
    """Host command (``RIG_COMMAND.CODE``); values from the DBC's value table."""

    ARM = _COMMAND["ARM"]
    DISARM = _COMMAND["DISARM"]
    START = _COMMAND["START"]
    STOP = _COMMAND["STOP"]
    ABORT = _COMMAND["ABORT"]
    RESET = _COMMAND["RESET"]


class Op(enum.IntEnum):
    """Parameter request operation (``RIG_PARAM_REQUEST.OP``); from the DBC."""

    WRITE = _OP["WRITE"]
    READ = _OP["READ"]


class ParamResult(enum.IntEnum):
    """Result of a parameter request (``RIG_PARAM_ACK.RESULT``); from the DBC."""

    OK = _RESULT["OK"]
    UNKNOWN_PARAM = _RESULT["UNKNOWN_PARAM"]
    OUT_OF_RANGE = _RESULT["OUT_OF_RANGE"]
    READ_ONLY = _RESULT["READ_ONLY"]
    BUSY = _RESULT["BUSY"]
    UNSUPPORTED = _RESULT["UNSUPPORTED"]
    BAD_OP = _RESULT["BAD_OP"]
    BAD_AXIS = _RESULT["BAD_AXIS"]


#: Fault cause bits of ``RIG_STATUS.FAULTS``, bit 0 first. A bit field has no
#: DBC value table; the order is the DBC comment's and ``RIG_FAULT_*`` of
#: firmware/core/rig_target.h, and tests/host/test_protocol.py checks both.
FAULT_BITS: tuple[str, ...] = (
    "UNDERRUN",
    "HEARTBEAT",
    "SHUTDOWN",
    "STROKE_LIMIT",
    "VELOCITY_LIMIT",
    "DRIVE_SEQUENCE",
    "ABORT",
    "BUFFER_OVERFLOW",
)

#: Fault cause bits of ``RIG_COUNTERS.FAULTS_EXT`` (page 5, a target of 2 axes
#: or more; protocol 3), bit 0 first, as the DBC comment has them.
FAULT_EXT_BITS: tuple[str, ...] = ("WARP_LIMIT",)

#: The largest number of axes one target runs (PROTOCOL.md, "Node and axis ids").
AXES_MAX = 4

#: The per-axis streams: axis 1's DBC name; axis a's is ``<name>_<a>``.
AXIS_STREAMS: tuple[str, ...] = ("RIG_DRIVE", "RIG_RESPONSE", "RIG_VALVE", "RIG_ACCEL")


def axis_message(stream: str, axis: int) -> str:
    """The DBC name of a per-axis stream of one axis.

    Parameters
    ----------
    stream : str
        Axis 1's message, one of :data:`AXIS_STREAMS` (e.g. ``"RIG_DRIVE"``).
    axis : int
        1..:data:`AXES_MAX`.

    Returns
    -------
    str
        ``stream`` for axis 1, ``f"{stream}_{axis}"`` otherwise (``RIG_DRIVE_2``).

    Raises
    ------
    InputError
        Not a per-axis stream, or no such axis.
    """
    if stream not in AXIS_STREAMS:
        raise InputError(
            f"{stream!r} is not a per-axis stream; those are {', '.join(AXIS_STREAMS)}"
        )
    if isinstance(axis, bool) or not isinstance(axis, int) or not 1 <= axis <= AXES_MAX:
        raise InputError(f"axis must be 1..{AXES_MAX}, got {axis!r}")
    return stream if axis == 1 else f"{stream}_{axis}"


def fault_names(faults: int, *, extended: bool = False) -> str:
    """The names of the set bits of a ``FAULTS`` value, comma-separated.

    Parameters
    ----------
    faults : int
        The latched fault bits, 0..255 (``RIG_STATUS.FAULTS``).
    extended : bool, optional
        `faults` is ``RIG_COUNTERS.FAULTS_EXT`` (:data:`FAULT_EXT_BITS`).

    Returns
    -------
    str
        e.g. ``"UNDERRUN, HEARTBEAT"``, or ``"no fault bit"``.
    """
    bits = FAULT_EXT_BITS if extended else FAULT_BITS
    names = [n for i, n in enumerate(bits) if faults >> i & 1]
    return ", ".join(names) or "no fault bit"


@functools.lru_cache(maxsize=1)
def param_ids() -> dict[str, int]:
    """Parameter name -> PARAM_ID, from the multiplexer of ``RIG_PARAM_REQUEST``.

    Returns
    -------
    dict of str to int
        e.g. ``{"RATE_HZ": 1, "KP": 2, ...}``, every multiplexed signal.
    """
    return _multiplexed("RIG_PARAM_REQUEST")


def _multiplexed(message: str) -> dict[str, int]:
    """Multiplexed signal name -> its multiplexer value, of one message."""
    out: dict[str, int] = {}
    for sig in _message(message).signals:
        if sig.multiplexer_ids:
            (value,) = sig.multiplexer_ids
            out[sig.name] = int(value)
    return out


@functools.lru_cache(maxsize=8)
def counter_pages(axes: int = 1) -> dict[int, tuple[str, ...]]:
    """``RIG_COUNTERS``' pages a target sends: page number -> its signals.

    From the DBC's multiplexer; the page of ``FAULTS_EXT`` comes from a
    target of 2 axes or more only (PROTOCOL.md).

    Parameters
    ----------
    axes : int, optional
        The target's axes (its ``AXES`` parameter), default 1.

    Returns
    -------
    dict of int to tuple of str
        e.g. ``{0: ("CRC_ERRORS", "COUNTER_ERRORS", "LOST_FRAMES"), ...,
        4: ("WORST_LATENESS_US",)}`` for one axis, in page order.
    """
    pages: dict[int, list[str]] = {}
    for name, page in _multiplexed("RIG_COUNTERS").items():
        pages.setdefault(page, []).append(name)
    return {p: tuple(pages[p]) for p in sorted(pages) if axes > 1 or "FAULTS_EXT" not in pages[p]}


def param_range(name: str) -> tuple[float, float]:
    """The DBC's physical range of a parameter (``RIG_PARAM_REQUEST``'s signal).

    Parameters
    ----------
    name : str
        e.g. ``"HEARTBEAT_TIMEOUT"``.

    Returns
    -------
    (float, float)
        Minimum and maximum, in the signal's unit.
    """
    sig = _message("RIG_PARAM_REQUEST").get_signal_by_name(name)
    if sig.minimum is None or sig.maximum is None:
        raise RigError(f"{dbc_path()}: RIG_PARAM_REQUEST.{name} has no range")
    return float(sig.minimum), float(sig.maximum)


@functools.lru_cache(maxsize=1)
def node_range() -> tuple[int, int]:
    """Node ids 1..N, from the DBC's id layout: node 1's ids are ``base + 1``
    with every base a multiple of the slot width (0x20: 31 nodes).

    Returns
    -------
    (int, int)
    """
    width = 0
    for m in load_database().messages:
        width = math.gcd(width, int(m.frame_id) - 1)
    if width < 2 or width & (width - 1):
        raise RigError(f"{dbc_path()}: frame ids are not base + 1 with power-of-two bases")
    return 1, width - 1


def protocol_version() -> int:
    """The protocol version, from the DBC's ``VERSION "ilcrig-rig-N"`` string.

    Returns
    -------
    int

    Raises
    ------
    RigError
        The DBC's version string is not of that form.
    """
    version = load_database().version or ""
    m = re.fullmatch(r"ilcrig-rig-(\d+)", version)
    if m is None:
        raise RigError(f"{dbc_path()}: VERSION {version!r} is not 'ilcrig-rig-<N>'")
    return int(m.group(1))


def cycle_time_s(message: str) -> float:
    """The DBC's ``GenMsgCycleTime`` of `message`, s.

    Parameters
    ----------
    message : str
        e.g. ``"RIG_HEARTBEAT"``.

    Returns
    -------
    float

    Raises
    ------
    RigError
        The message has no cycle time.
    """
    ms = _message(message).cycle_time
    if not ms:
        raise RigError(f"{dbc_path()}: {message} has no GenMsgCycleTime")
    return float(ms) / 1000.0


def _senders(node: str) -> tuple[str, ...]:
    return tuple(m.name for m in load_database().messages if node in m.senders)


def target_messages() -> tuple[str, ...]:
    """Names of the messages the target sends (DBC sender ``RIGTARGET``)."""
    return _senders("RIGTARGET")


def host_messages() -> tuple[str, ...]:
    """Names of the messages the host sends (DBC sender ``HOST``)."""
    return _senders("HOST")


# --------------------------------------------------------------------------
# CRC
# --------------------------------------------------------------------------


def _crc_table() -> list[int]:
    poly = 0x1D  # SAE J1850, as PROTOCOL.md and the DBC's CRC comment define it
    table = []
    for i in range(256):
        c = i
        for _ in range(8):
            c = ((c << 1) ^ poly) & 0xFF if c & 0x80 else (c << 1) & 0xFF
        table.append(c)
    return table


_TABLE = _crc_table()
_TABLE_NP = np.array(_TABLE, dtype=np.uint8)


def crc8(data: bytes, crc: int = 0xFF, *, final: bool = True) -> int:
    """CRC-8 SAE J1850: poly 0x1D, init 0xFF, xor-out 0xFF, not reflected.

    Parameters
    ----------
    data : bytes
        The bytes to cover.
    crc : int, optional
        Running value (for chaining with ``final=False``).
    final : bool, optional
        Apply the xor-out.

    Returns
    -------
    int
        0..255; ``crc8(b"123456789") == 0x4B``.
    """
    t = _TABLE
    for b in data:
        crc = t[crc ^ b]
    return crc ^ 0xFF if final else crc


def frame_crc(frame_id: int, payload: bytes | bytearray) -> int:
    """E2E CRC of a frame: over ``id >> 8, id & 0xFF`` then ``payload[1:]``.

    Parameters
    ----------
    frame_id : int
        11-bit frame id as on the bus (node offset included).
    payload : bytes or bytearray
        The whole frame payload (byte 0, the CRC itself, is skipped).

    Returns
    -------
    int
    """
    c = crc8(bytes(((frame_id >> 8) & 0x07, frame_id & 0xFF)), final=False)
    return crc8(bytes(payload[1:]), c)


def frame_crc_batch(frame_id: int, data: NDArray[np.uint8]) -> NDArray[np.uint8]:
    """:func:`frame_crc` of many frames of one id at once.

    The CRC has no reflection, so over payloads of one length it is affine in
    the bits: the CRC of the id and an all-zero payload, xor one term per
    payload byte (:func:`_crc_terms`, looked up two bytes at a time).

    Parameters
    ----------
    frame_id : int
        11-bit frame id, node offset included.
    data : ndarray of uint8, shape (k, dlc)
        Payloads (byte 0, the CRC, is skipped); dlc <= 8.

    Returns
    -------
    ndarray of uint8, shape (k,)
    """
    k, length = data.shape
    if length == 8:
        full = np.ascontiguousarray(data, dtype=np.uint8)
    else:
        full = np.zeros((k, 8), dtype=np.uint8)
        full[:, :length] = data
    terms = _crc_terms(length)[full.view("<u2") + _CRC_WORD_OFFSETS]
    const = frame_crc(frame_id, bytes(length))
    return np.asarray(np.bitwise_xor.reduce(terms, axis=1) ^ np.uint8(const), dtype=np.uint8)


#: Where each of the four 16-bit words of a payload starts in :func:`_crc_terms`.
_CRC_WORD_OFFSETS = np.arange(4, dtype=np.intp) << 16


@functools.lru_cache(maxsize=8)
def _crc_terms(length: int) -> NDArray[np.uint8]:
    """What each 16-bit word of a `length`-byte payload adds to its frame CRC.

    Returns
    -------
    ndarray of uint8, shape (4 * 65536,)
        Entry ``j * 65536 + w``: the CRC term (init 0, no xor-out) of bytes
        ``2j`` (low byte of `w`) and ``2j + 1`` (high byte) of the payload,
        zero for byte 0 (the CRC) and for bytes past `length`.
    """
    byte = np.zeros((8, 256), dtype=np.uint8)
    for pos in range(1, length):
        v = _TABLE_NP[np.arange(256)]
        for _ in range(length - 1 - pos):  # the zero bytes after it
            v = _TABLE_NP[v]
        byte[pos] = v
    words = byte[0::2, None, :] ^ byte[1::2, :, None]  # [j, high, low]
    return np.ascontiguousarray(words.reshape(-1))


class Layout:
    """Vectorised pack and unpack of one message, from its DBC signals.

    The fast path of a play: drive frames are packed and response frames
    unpacked thousands at a time, with the start bit, length and signedness
    of every signal taken from the DBC (cantools stays the source; a test
    checks every field against cantools' own encode and decode). Only
    little-endian signals of messages up to 8 bytes, which every rig frame is.

    Parameters
    ----------
    message : cantools Message
        From :func:`load_database`.
    """

    def __init__(self, message: Message) -> None:
        if message.length > 8:
            raise RigError(f"{message.name}: the fast path takes frames of up to 8 bytes")
        self.name = str(message.name)
        self.length = int(message.length)
        self.fields: dict[str, tuple[int, int, bool]] = {}
        for sig in message.signals:
            if sig.byte_order != "little_endian" or sig.multiplexer_ids:
                raise RigError(
                    f"{message.name}.{sig.name}: the fast path takes little-endian, "
                    "non-multiplexed signals only"
                )
            self.fields[str(sig.name)] = (int(sig.start), int(sig.length), bool(sig.is_signed))

    def unpack(
        self, data: NDArray[np.uint8], names: tuple[str, ...] | None = None
    ) -> dict[str, NDArray[np.int64]]:
        """Raw signal values of many frames.

        Parameters
        ----------
        data : ndarray of uint8, shape (k, length)
            Payloads.
        names : tuple of str, optional
            Only these signals. Default: every signal.

        Returns
        -------
        dict of str to ndarray of int64, shape (k,)
        """
        if data.shape[1] == 8:
            full = np.ascontiguousarray(data, dtype=np.uint8)
        else:
            full = np.zeros((data.shape[0], 8), dtype=np.uint8)
            full[:, : self.length] = data[:, : self.length]
        word = full.view("<u8")[:, 0]
        out: dict[str, NDArray[np.int64]] = {}
        for name in self.fields if names is None else names:
            start, length, signed = self.fields[name]
            if signed:  # the field's top bit to bit 63, then an arithmetic shift down
                top = (word << np.uint64(64 - start - length)).view(np.int64)
                out[name] = top >> np.int64(64 - length)
            else:
                out[name] = ((word >> np.uint64(start)) & np.uint64((1 << length) - 1)).astype(
                    np.int64
                )
        return out

    def pack(self, values: dict[str, NDArray[np.int64]], k: int) -> NDArray[np.uint8]:
        """Payloads of many frames from raw signal values (absent signals are 0).

        Parameters
        ----------
        values : dict of str to array_like of int, shape (k,)
            Raw values (no scaling), in range.
        k : int
            Number of frames.

        Returns
        -------
        ndarray of uint8, shape (k, length)
        """
        word = np.zeros(k, dtype=np.uint64)
        for name, v in values.items():
            start, length, _ = self.fields[name]
            raw = np.asarray(v, dtype=np.int64) & ((1 << length) - 1)
            word |= raw.astype(np.uint64) << np.uint64(start)
        data = np.empty((k, self.length), dtype=np.uint8)
        for j in range(self.length):
            data[:, j] = ((word >> np.uint64(8 * j)) & np.uint64(0xFF)).astype(np.uint8)
        return data


# --------------------------------------------------------------------------
# encode / decode
# --------------------------------------------------------------------------


class FrameError(enum.Enum):
    """Why a received frame was not decoded."""

    FOREIGN = "foreign"  #: not a target-to-host frame of this node (or extended id)
    BAD_DLC = "bad DLC"  #: length differs from the DBC's
    BAD_CRC = "bad CRC"  #: E2E CRC mismatch


@dataclass(frozen=True)
class Decoded:
    """A received frame, checked and decoded.

    Attributes
    ----------
    name : str
        The DBC message name (node 1), or ``""`` for a foreign frame.
    signals : dict of str to int
        Raw signal values (no scaling); empty when `error` is set.
    error : FrameError or None
        Why the frame was refused, or None for a good frame.
    """

    name: str
    signals: dict[str, int] = field(default_factory=dict)
    error: FrameError | None = None

    @property
    def ok(self) -> bool:
        """True for a good frame."""
        return self.error is None


class Codec:
    """Frame bytes of one node's messages, both ways.

    Parameters
    ----------
    node : int
        Node id 1..31: frame ids are the DBC's plus ``node - 1``.
    """

    def __init__(self, node: int) -> None:
        self.node = int(node)
        self.offset = self.node - 1
        self.db = load_database()
        self.messages = {m.name: m for m in self.db.messages}
        self._by_id = {m.frame_id + self.offset: m for m in self.db.messages}
        self._incoming = set(target_messages())

    def frame_id(self, name: str) -> int:
        """Bus id of a message for this node.

        Parameters
        ----------
        name : str
            DBC message name.

        Returns
        -------
        int
        """
        return int(self.messages[name].frame_id) + self.offset

    def scale(self, message: str, signal: str) -> float:
        """The DBC scale of a signal (physical = raw * scale).

        Parameters
        ----------
        message, signal : str
            DBC message and signal names.

        Returns
        -------
        float
        """
        return float(self.messages[message].get_signal_by_name(signal).scale)

    def encode(
        self, name: str, signals: dict[str, Any], *, counter: int, scaling: bool = True
    ) -> tuple[int, bytes]:
        """Encode a frame with its alive counter and E2E CRC.

        Parameters
        ----------
        name : str
            DBC message name.
        signals : dict
            Signal values (physical with `scaling`, raw without); CRC and
            COUNTER are filled in.
        counter : int
            Alive counter, 0..15.
        scaling : bool, optional
            Values are physical (True, checked against the DBC's ranges) or
            raw (False).

        Returns
        -------
        frame_id : int
            Bus id (node offset included).
        data : bytes
        """
        m = self.messages[name]
        data = bytearray(
            m.encode(
                {"CRC": 0, "COUNTER": counter & 0x0F, **signals}, scaling=scaling, strict=scaling
            )
        )
        fid = self.frame_id(name)
        data[0] = frame_crc(fid, data)
        return fid, bytes(data)

    def decode(self, frame_id: int, data: bytes, *, extended: bool = False) -> Decoded:
        """Check and decode a received frame of the target (raw values).

        Parameters
        ----------
        frame_id : int
            Bus id.
        data : bytes
            Payload.
        extended : bool, optional
            The frame has a 29-bit id (never the target's).

        Returns
        -------
        Decoded
        """
        m = self._by_id.get(frame_id)
        if m is None or extended or m.name not in self._incoming:
            return Decoded("", error=FrameError.FOREIGN)
        if len(data) != m.length:
            return Decoded(m.name, error=FrameError.BAD_DLC)
        if frame_crc(frame_id, data) != data[0]:
            return Decoded(m.name, error=FrameError.BAD_CRC)
        sig = m.decode(bytes(data), decode_choices=False, scaling=False)
        assert isinstance(sig, dict)
        return Decoded(m.name, {k: int(v) for k, v in sig.items()})  # type: ignore[arg-type]

    @functools.cache  # noqa: B019 - one Codec per node, kept for the session
    def layout(self, name: str) -> Layout:
        """The vectorised :class:`Layout` of a message.

        Parameters
        ----------
        name : str
            DBC message name.

        Returns
        -------
        Layout
        """
        return Layout(self.messages[name])

    def encode_batch(
        self, name: str, values: dict[str, NDArray[np.int64]], counters: NDArray[np.int64]
    ) -> NDArray[np.uint8]:
        """Payloads of many frames of one message, with counters and E2E CRCs.

        Parameters
        ----------
        name : str
            DBC message name.
        values : dict of str to ndarray of int, shape (k,)
            Raw signal values.
        counters : ndarray of int, shape (k,)
            Alive counters (taken mod 16).

        Returns
        -------
        ndarray of uint8, shape (k, length)
        """
        k = int(np.asarray(counters).size)
        data = self.layout(name).pack({**values, "COUNTER": np.asarray(counters) & 0x0F}, k)
        data[:, 0] = frame_crc_batch(self.frame_id(name), data)
        return data

    def name_of(self, frame_id: int) -> str | None:
        """The message name of a bus id of this node.

        Parameters
        ----------
        frame_id : int
            Bus id.

        Returns
        -------
        str or None
            None when the id is none of this node's.
        """
        m = self._by_id.get(frame_id)
        return None if m is None else str(m.name)
