"""ilcrig.protocol: everything derived from can_dbc/rig.dbc, checked against
independent oracles (crccheck's CRC-8/SAE-J1850, the DBC read by cantools here,
the firmware's C headers) and against hand-written protocol numbers in host/src."""

from __future__ import annotations

import ast
import re
from pathlib import Path

import cantools
import numpy as np
import pytest
from crccheck.crc import Crc8SaeJ1850

from ilcrig import protocol
from ilcrig.errors import InputError
from ilcrig.protocol import Codec, Command, FrameError, Op, ParamResult, State

ROOT = Path(__file__).resolve().parents[2]
SRC = ROOT / "host" / "src" / "ilcrig"
DB = cantools.database.load_file(str(ROOT / "can_dbc" / "rig.dbc"))


def test_crc8_matches_crccheck_and_the_firmware_table():
    assert protocol.crc8(b"123456789") == 0x4B == Crc8SaeJ1850.calc(b"123456789")
    for data in (b"", b"\x00", bytes(range(256)), b"ilcrig" * 7):
        assert protocol.crc8(data) == Crc8SaeJ1850.calc(data)
    c = (ROOT / "firmware/core/rig_crc8.c").read_text()
    body = c[c.index("rig_crc8_table[256] = {"):]
    body = body[: body.index("};")]
    table = [int(v, 16) for v in re.findall(r"0x([0-9A-Fa-f]{2})", body)]
    assert table == protocol._TABLE


def test_frame_crc_covers_id_and_payload():
    data = bytes([0, 1, 2, 3, 4, 5, 6, 7])
    assert protocol.frame_crc(0x101, data) != protocol.frame_crc(0x102, data)
    assert protocol.frame_crc(0x101, data) == Crc8SaeJ1850.calc(bytes([1, 1]) + data[1:])


def test_dbc_is_the_repository_copy_or_package_data():
    """Editable checkout: can_dbc/rig.dbc itself; installed wheel: ilcrig/data/rig.dbc
    (copied there by host/setup.py's build step)."""
    p = protocol.dbc_path()
    assert p.is_file() and p.name == "rig.dbc"
    assert p == ROOT / "can_dbc" / "rig.dbc" or p.parent.name == "data"


@pytest.mark.parametrize(
    "enum, message, signal",
    [
        (State, "RIG_STATUS", "STATE"),
        (Command, "RIG_COMMAND", "CODE"),
        (Op, "RIG_PARAM_REQUEST", "OP"),
        (Op, "RIG_PARAM_ACK", "OP"),
        (ParamResult, "RIG_PARAM_ACK", "RESULT"),
    ],
)
def test_enums_are_the_dbc_value_tables(enum, message, signal):
    choices = DB.get_message_by_name(message).get_signal_by_name(signal).choices
    assert {str(name): int(v) for v, name in choices.items()} == {m.name: m.value for m in enum}


def test_parameter_ids_are_the_multiplexer_of_the_request_and_the_ack():
    for name in ("RIG_PARAM_REQUEST", "RIG_PARAM_ACK"):
        m = DB.get_message_by_name(name)
        ids = {s.name: s.multiplexer_ids[0] for s in m.signals if s.multiplexer_ids}
        assert ids == protocol.param_ids()
    assert {"KP", "KI", "KD", "KFF", "HARD_VALVE"} <= set(protocol.param_ids())


def test_version_periods_and_directions_come_from_the_dbc():
    assert DB.version == f"ilcrig-rig-{protocol.protocol_version()}"
    assert protocol.cycle_time_s("RIG_HEARTBEAT") == DB.get_message_by_name(
        "RIG_HEARTBEAT").cycle_time / 1000
    assert set(protocol.target_messages()) == {
        m.name for m in DB.messages if m.senders == ["RIGTARGET"]}
    assert set(protocol.host_messages()) == {m.name for m in DB.messages if m.senders == ["HOST"]}


def test_fault_bits_agree_with_the_dbc_comment_and_the_firmware():
    comment = DB.get_message_by_name("RIG_STATUS").get_signal_by_name("FAULTS").comment
    words = dict(re.findall(r"bit(\d) ([a-z ]+)", comment))
    for i, name in enumerate(protocol.FAULT_BITS):
        assert name.split("_")[0].lower() in words[str(i)], (i, name, words[str(i)])
    header = (ROOT / "firmware" / "core" / "rig_target.h").read_text()
    c_bits = {m[0]: int(m[1]) for m in re.findall(r"#define RIG_FAULT_(\w+)\s+\(1u << (\d)\)",
                                                 header)}
    assert c_bits == {name: i for i, name in enumerate(protocol.FAULT_BITS)}
    assert protocol.fault_names(0b11) == "UNDERRUN, HEARTBEAT"
    assert protocol.fault_names(0) == "no fault bit"


def test_fault_ext_bits_agree_with_the_dbc_comment():
    comment = DB.get_message_by_name("RIG_COUNTERS").get_signal_by_name("FAULTS_EXT").comment
    words = dict(re.findall(r"bit(\d) ([a-z ]+)", comment))
    for i, name in enumerate(protocol.FAULT_EXT_BITS):
        assert name.replace("_", " ").lower() in words[str(i)], (i, name, words)
    header = (ROOT / "firmware" / "core" / "rig_proto.h").read_text()
    assert re.search(r"#define RIG_PROTO_FAULT_EXT_WARP 0x0001u", header)


def test_axis_streams_are_the_dbcs_with_the_axis_offset():
    """Axis a's stream is axis 1's DBC message + 0x100 (a - 1), with its layout;
    the node offset adds as for every id; RIG_FORCE is axis 1's alone."""
    for stream in protocol.AXIS_STREAMS:
        first = DB.get_message_by_name(stream)
        for axis in range(1, protocol.AXES_MAX + 1):
            name = protocol.axis_message(stream, axis)
            m = DB.get_message_by_name(name)
            assert m.frame_id == first.frame_id + 0x100 * (axis - 1), name
            assert [(s.name, s.start, s.length, s.scale) for s in m.signals] == [
                (s.name, s.start, s.length, s.scale) for s in first.signals], name
            assert Codec(5).frame_id(name) == m.frame_id + 4
    assert protocol.axis_message("RIG_DRIVE", 1) == "RIG_DRIVE"
    assert protocol.axis_message("RIG_ACCEL", 3) == "RIG_ACCEL_3"
    assert "RIG_FORCE_2" not in {m.name for m in DB.messages}
    for bad in (0, 5, 1.0, True):
        with pytest.raises(InputError, match="axis must be 1..4"):
            protocol.axis_message("RIG_DRIVE", bad)
    with pytest.raises(InputError, match="not a per-axis stream"):
        protocol.axis_message("RIG_FORCE", 2)
    assert protocol.ParamResult.BAD_AXIS == 7
    assert DB.get_message_by_name("RIG_PARAM_REQUEST").get_signal_by_name("AXIS").start == 60


def test_codec_round_trip_node_offset_and_typed_errors():
    c = Codec(3)
    fid, data = c.encode("RIG_RESPONSE", {"SEQ": 7, "POSITION0": -1.5, "POSITION1": 2.25},
                         counter=5)
    assert fid == DB.get_message_by_name("RIG_RESPONSE").frame_id + 2
    d = c.decode(fid, data)
    assert d.ok and d.name == "RIG_RESPONSE"
    assert d.signals["SEQ"] == 7 and d.signals["COUNTER"] == 5
    assert d.signals["POSITION0"] == -150 and d.signals["POSITION1"] == 225
    assert data[0] == Crc8SaeJ1850.calc(bytes([fid >> 8, fid & 0xFF]) + data[1:])
    bad = bytes([data[0] ^ 1]) + data[1:]
    assert c.decode(fid, bad).error is FrameError.BAD_CRC
    assert c.decode(fid, data[:7]).error is FrameError.BAD_DLC
    assert c.decode(fid, data, extended=True).error is FrameError.FOREIGN
    assert Codec(1).decode(fid, data).error is FrameError.FOREIGN  # node 3's frame
    hfid, hdata = c.encode("RIG_DRIVE", {"SEQ": 0, "SAMPLE0": 0, "SAMPLE1": 0}, counter=0)
    assert c.decode(hfid, hdata).error is FrameError.FOREIGN  # host frames are not the target's


# --------------------------------------------------------------------------
# no protocol number written by hand outside ilcrig.protocol
# --------------------------------------------------------------------------

#: Names whose values are protocol numbers: compared or mapped to literals,
#: they are a second copy of the DBC.
_PROTOCOL_NAMES = {"state", "STATE", "code", "CODE", "op", "OP", "result", "RESULT",
                   "PARAM_ID", "param_id", "pid", "faults", "FAULTS"}
_IDS = {m.frame_id for m in DB.messages}


def _literal_ints(node: ast.AST) -> list[int]:
    if isinstance(node, ast.Constant) and type(node.value) is int:
        return [node.value]
    if isinstance(node, (ast.Tuple, ast.List, ast.Set)):
        return [v for e in node.elts for v in _literal_ints(e)]
    return []


def _name_of(node: ast.AST) -> str | None:
    if isinstance(node, ast.Name):
        return node.id
    if isinstance(node, ast.Attribute):
        return node.attr
    if isinstance(node, ast.Subscript) and isinstance(node.slice, ast.Constant):
        return str(node.slice.value)
    return None


def _hand_written(path: Path) -> list[str]:
    tree = ast.parse(path.read_text())
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Compare):
            sides = [node.left, *node.comparators]
            names = {_name_of(s) for s in sides} & _PROTOCOL_NAMES
            nums = [v for s in sides for v in _literal_ints(s)]
            if names and nums:
                found.append(f"{path.name}:{node.lineno}: {sorted(names)} compared with {nums}")
        if isinstance(node, ast.Dict):
            keys = [k.value for k in node.keys if isinstance(k, ast.Constant)]
            vals = [v for v in node.values if _literal_ints(v)]
            msg_or_sig = {m.name for m in DB.messages} | {
                s.name for m in DB.messages for s in m.signals}
            choice_names = {str(n) for m in DB.messages for s in m.signals
                            for n in (s.choices or {}).values()}
            if vals and any(isinstance(k, str) and (k in msg_or_sig or k in choice_names)
                            and k not in ("CRC", "COUNTER") for k in keys):
                found.append(f"{path.name}:{node.lineno}: dict of protocol names to numbers")
        if isinstance(node, ast.Constant) and type(node.value) is int and node.value in _IDS:
            seg = ast.get_source_segment(path.read_text(), node) or ""
            if seg.lower().startswith("0x"):
                found.append(f"{path.name}:{node.lineno}: frame id {seg}")
    return found


def test_no_protocol_numbers_written_by_hand_in_host_src():
    found = []
    for path in sorted(SRC.glob("*.py")):
        if path.name != "protocol.py":
            found += _hand_written(path)
    assert found == []


def test_the_checker_finds_what_it_looks_for(tmp_path):
    bad = tmp_path / "bad.py"
    bad.write_text("if rig.state in (1, 3):\n    pass\n_CMD = {'ARM': 1}\nX = 0x0A1\n"
                   "ok = s['RESULT'] != 0\n")
    found = _hand_written(bad)
    assert len(found) == 4, found


@pytest.mark.parametrize("name", [m.name for m in DB.messages
                                  if not any(s.multiplexer_ids for s in m.signals)])
def test_fast_path_equals_cantools(name):
    """The vectorised layout packs and unpacks every field as cantools does."""
    m = DB.get_message_by_name(name)
    c = Codec(4)
    layout = c.layout(name)
    rng = np.random.default_rng(7)
    k = 200
    values = {}
    for s in m.signals:
        lo, hi = (-(1 << (s.length - 1)), (1 << (s.length - 1)) - 1) if s.is_signed else (
            0, (1 << s.length) - 1)
        values[s.name] = rng.integers(lo, hi, size=k, endpoint=True)
    data = layout.pack(values, k)
    for i in range(k):
        raw = {n: int(v[i]) for n, v in values.items()}
        assert bytes(data[i]) == m.encode(raw, scaling=False, strict=False)
    back = layout.unpack(data)
    for i in range(0, k, 17):
        dec = m.decode(bytes(data[i]), scaling=False, decode_choices=False)
        assert {n: int(back[n][i]) for n in back} == dec
    fid = c.frame_id(name)
    crc = protocol.frame_crc_batch(fid, data)
    assert [int(x) for x in crc] == [protocol.frame_crc(fid, bytes(row)) for row in data]
    given = {n: v for n, v in values.items() if n not in ("CRC", "COUNTER")}
    enc = c.encode_batch(name, given, np.arange(k))
    names = {s.name for s in m.signals}
    for i in range(0, k, 13):
        # every message, either way: cantools reads back what the batch encoder
        # packed, its COUNTER and its CRC over the frame
        dec = m.decode(bytes(enc[i]), scaling=False, decode_choices=False)
        assert {n: dec[n] for n in given} == {n: int(v[i]) for n, v in given.items()}
        if "COUNTER" in names:
            assert dec["COUNTER"] == i % 16
        if "CRC" in names:
            assert dec["CRC"] == protocol.frame_crc(fid, bytes(enc[i]))
        if name in protocol.target_messages():
            d = c.decode(fid, bytes(enc[i]))
            assert d.ok and d.signals["COUNTER"] == i % 16


@pytest.mark.parametrize("name", ["RIG_DRIVE", "RIG_RESPONSE", "RIG_VALVE"])
def test_fast_path_decodes_random_payloads_as_cantools(name):
    """Random payload bytes (every bit pattern, not only values the layout packed):
    the vectorised unpack equals cantools' decode on every frame, and the batch CRC
    check refuses exactly the frames the cantools-backed Codec.decode refuses."""
    m = DB.get_message_by_name(name)
    c = Codec(2)
    fid = c.frame_id(name)
    rng = np.random.default_rng(16)
    data = rng.integers(0, 256, size=(3000, m.length), dtype=np.uint8)
    good = rng.random(len(data)) < 0.5  # half of them get their right CRC
    data[good, 0] = protocol.frame_crc_batch(fid, data[good])
    got = c.layout(name).unpack(data)
    bad_crc = protocol.frame_crc_batch(fid, data) != data[:, 0]
    assert 1000 < int(np.sum(~bad_crc)) < 2000
    for i, row in enumerate(data):
        assert {n: int(v[i]) for n, v in got.items()} == m.decode(
            bytes(row), scaling=False, decode_choices=False), i
        if name in protocol.target_messages():
            d = c.decode(fid, bytes(row))
            assert (d.error is FrameError.BAD_CRC) == bool(bad_crc[i]), i
            if d.ok:
                assert d.signals == {n: int(v[i]) for n, v in got.items()}, i


def test_the_plays_response_path_stores_what_cantools_decodes():
    """The capture path of a play (session.Rig._take: batch DLC, CRC and SEQ checks,
    vectorised unpack) on random response payloads with a valid CRC and SEQ: every
    sample it stores is cantools' decode of that frame."""
    from ilcrig import session  # python-can lives in the session layer only

    m = DB.get_message_by_name("RIG_RESPONSE")
    c = Codec(1)
    fid = c.frame_id("RIG_RESPONSE")
    rng = np.random.default_rng(1616)
    k = 2500
    data = rng.integers(0, 256, size=(k, m.length), dtype=np.uint8)
    first = 1000
    data = c.layout("RIG_RESPONSE").pack(
        {**c.layout("RIG_RESPONSE").unpack(data), "SEQ": first + np.arange(k)}, k)
    data[:, 0] = protocol.frame_crc_batch(fid, data)
    st = session._Stream(c, "RIG_RESPONSE", "response", "POSITION", first + k)
    st.raw[:] = np.nan
    st.expected = first
    rig = object.__new__(session.Rig)  # _take uses no state of an open session
    rig._take(st, data, np.full(k, m.length, dtype=np.uint8))
    assert st.expected == first + k
    for i in range(k):
        d = m.decode(bytes(data[i]), scaling=False, decode_choices=False)
        assert d["SEQ"] == first + i
        assert (st.raw[2 * (first + i)], st.raw[2 * (first + i) + 1]) == (
            d["POSITION0"], d["POSITION1"])
    assert np.isnan(st.raw[: 2 * first]).all()
