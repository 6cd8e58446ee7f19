"""The frame I/O of a play (session._FrameIO) on a datagram socket pair.

This kernel has no CAN, so python-can's CAN_RAW socket cannot be made here;
a Unix datagram socket pair carries the same 16-byte ``struct can_frame``
records through the same calls (tests/hil runs them on vcan). Each case runs
back to back on the batched path (one ``sendmmsg``/``recvmmsg`` per batch)
and on the one-call-per-frame fallback.
"""

from __future__ import annotations

import ctypes
import errno
import socket
import struct
import threading
import types
import warnings

import numpy as np
import pytest

from ilcrig import session
from ilcrig.errors import RigError

BUS = types.SimpleNamespace(channel_info="test pair")


@pytest.fixture(params=["mmsg", "per-frame"])
def path(request, monkeypatch):
    monkeypatch.setattr(session, "_fallback_reported", False)
    if request.param == "per-frame":
        monkeypatch.setattr(session, "_libc_mmsg", lambda: None)
    return request.param


@pytest.fixture
def pair():
    a, b = socket.socketpair(socket.AF_UNIX, socket.SOCK_DGRAM)
    yield a, b
    a.close()
    b.close()


def _frame_io(sock, path):
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        io = session._FrameIO(BUS, sock)
    assert (io.mmsg is not None) == (path == "mmsg")
    assert len(caught) == (path == "per-frame")
    return io


def _reader(sock, n):
    """Read `n` records on `sock` in a thread; returns (thread, records)."""
    got: list[bytes] = []

    def run():
        sock.settimeout(5.0)
        while len(got) < n:
            got.append(sock.recv(64))

    t = threading.Thread(target=run, daemon=True)
    t.start()
    return t, got


def test_send_many_batches_every_frame_once_in_order(path, pair):
    # more than one batch, and far more than a Unix datagram queue holds (about
    # ten): the sender must wait for room (EAGAIN) without losing a frame
    a, b = pair
    io = _frame_io(a, path)
    t, got = _reader(b, 50)  # first 8-byte frames, so the buffers hold bytes past a DLC of 6
    io.send(0x7FF, np.full((50, 8), 0xEE, dtype=np.uint8), 0, 50)
    t.join(5.0)
    assert len(got) == 50 and all(r[8:16] == b"\xee" * 8 for r in got)
    n = session._BATCH + 904
    data = np.zeros((n + 10, 6), dtype=np.uint8)
    data[:, 0:4] = np.arange(n + 10, dtype="<u4").view(np.uint8).reshape(-1, 4)
    data[:, 4:6] = 0xA5
    t, got = _reader(b, n)
    assert io.send(0x123, data, 10, n + 10) == n + 10
    t.join(10.0)
    assert len(got) == n
    for i, rec in enumerate(got):
        assert len(rec) == 16
        can_id, dlc = struct.unpack_from("<IB", rec)
        assert (can_id, dlc, rec[5:8]) == (0x123, 6, b"\0\0\0")
        assert rec[8:14] == bytes(data[10 + i]), i
        assert rec[14:16] == b"\0\0", i  # past the DLC: zero, whatever the buffer held before


def test_send_of_nothing_sends_nothing(path, pair):
    a, b = pair
    io = _frame_io(a, path)
    assert io.send(0x123, np.zeros((4, 8), dtype=np.uint8), 3, 3) == 3
    b.setblocking(False)
    with pytest.raises(BlockingIOError):
        b.recv(64)


def test_recv_splits_frames_and_drops_records_of_another_size(path, pair):
    a, b = pair
    io = _frame_io(a, path)
    records = [
        struct.pack("<IB3x8s", 0x2A9, 8, bytes(range(8))),
        struct.pack("<IB3x8s", 0x80000000 | 0x12345, 8, b"\xff" * 8),  # 29-bit
        b"\x01" * 10,  # not a can_frame: dropped
        struct.pack("<IB3x8s", 0x40000000 | 0x2A9, 0, b"\0" * 8),  # remote
        struct.pack("<IB3x8s", 0x0C9, 3, b"abc\0\0\0\0\0"),
    ]
    for r in records:
        b.send(r)
    ids, ext, dlc, data = io.recv(1.0)
    assert ids.tolist() == [0x2A9, 0x12345, 0x2A9, 0x0C9]
    assert ext.tolist() == [False, True, True, False]
    assert dlc.tolist() == [8, 8, 0, 3]
    assert data[0].tolist() == list(range(8))
    assert bytes(data[3, :3]) == b"abc"
    # the buffer is reused: what recv returned stays as it was
    b.send(struct.pack("<IB3x8s", 0x111, 1, b"\x07" + b"\0" * 7))
    ids2, _, _, data2 = io.recv(1.0)
    assert ids2.tolist() == [0x111] and data2[0, 0] == 7
    assert ids.tolist() == [0x2A9, 0x12345, 0x2A9, 0x0C9] and data[0].tolist() == list(range(8))


def test_recv_waits_up_to_the_timeout_and_returns_nothing(path, pair):
    io = _frame_io(pair[0], path)
    ids, ext, dlc, data = io.recv(0.05)
    assert ids.shape == ext.shape == dlc.shape == (0,) and data.shape == (0, 8)


def test_a_record_cut_short_is_dropped(pair, monkeypatch):
    # a CAN FD frame (72 bytes) on a socket that asked for none: never read as
    # a classic frame (recvmmsg's MSG_TRUNC)
    monkeypatch.setattr(session, "_fallback_reported", False)
    a, b = pair
    io = _frame_io(a, "mmsg")
    b.send(struct.pack("<IB3x64s", 0x2A9, 64, b"\x01" * 64))
    b.send(struct.pack("<IB3x8s", 0x2AA, 8, b"\x02" * 8))
    ids, _, _, _ = io.recv(1.0)
    assert ids.tolist() == [0x2AA]


def test_a_kernel_without_the_batch_calls_falls_back_once(pair, monkeypatch):
    monkeypatch.setattr(session, "_fallback_reported", False)
    calls = {"n": 0}

    def enosys(*_args):
        calls["n"] += 1
        ctypes.set_errno(errno.ENOSYS)
        return -1

    monkeypatch.setattr(session, "_libc_mmsg", lambda: (enosys, enosys))
    a, b = pair
    io = session._FrameIO(BUS, a)
    assert io.mmsg is not None
    t, got = _reader(b, 3)
    with pytest.warns(RuntimeWarning, match="kernel has no sendmmsg/recvmmsg") as caught:
        io.send(0x155, np.full((3, 8), 9, dtype=np.uint8), 0, 3)
        b.send(struct.pack("<IB3x8s", 0x0C9, 1, b"\x05" + b"\0" * 7))
        ids, _, _, _ = io.recv(1.0)
        session._FrameIO(BUS, a)  # a second one says nothing
    t.join(5.0)
    assert len(caught) == 1
    assert calls["n"] == 1 and io.mmsg is None
    assert len(got) == 3 and all(struct.unpack_from("<I", r)[0] == 0x155 for r in got)
    assert ids.tolist() == [0x0C9]


def test_a_send_the_kernel_refuses_is_a_rig_error(path, pair):
    a, b = pair
    io = _frame_io(a, path)
    b.close()
    with pytest.raises(RigError, match="cannot send on test pair"):
        io.send(0x123, np.zeros((2, 8), dtype=np.uint8), 0, 2)
