"""The C tables against can_dbc/rig.dbc, so that they cannot drift apart.

usage: check_dbc.py DUMP_TABLES RIG_DBC PROTOCOL_MD

DUMP_TABLES is the tests/target/dump_tables program (the C side). Checked:
  * the DBC's VERSION is "ilcrig-rig-<RIG_PROTO_VERSION>";
  * every multiplexed value signal of RIG_PARAM_REQUEST and RIG_PARAM_ACK is in
    the C parameter table and vice versa, with the DBC's multiplexer id as its
    PARAM_ID and the DBC's [min|max] as its range (raw units x scale);
  * the plant-file keys that share a range with a parameter have the DBC's
    [min|max] in the plant table;
  * frame ids (node 1) and lengths of every axis, and the value tables CODE,
    OP, RESULT and STATE, are those of the DBC; every axis's stream
    RIG_<KIND>_<a> sits at RIG_<KIND>'s id + 0x100 (a - 1) with axis 1's
    layout (the firmware packs every axis with axis 1's code);
  * the worst-case bus loads of rig_busload.h, from the DBC's lengths, cycle
    times and counter pages;
  * can_dbc/PROTOCOL.md's PARAM_ID table names the same ids, access and
    scope (a per-axis parameter's row says "per axis").
Prints one line per mismatch and exits 1, or prints a summary and exits 0.
"""
from __future__ import annotations

import math
import re
import subprocess
import sys

import cantools

# plant-file key -> parameter whose range it shares (same units: the DBC's phys)
SHARED = {
    "rate_hz": "RATE_HZ",
    "controller.kp": "KP",
    "controller.ki": "KI",
    "controller.kd": "KD",
    "controller.kff": "KFF",
    "limits.stroke_mm": "LIMIT_STROKE",
    "limits.velocity_mm_s": "LIMIT_VELOCITY",
    "limits.acceleration_mm_s2": "LIMIT_ACCELERATION",
    "target.heartbeat_timeout_ms": "HEARTBEAT_TIMEOUT",
}
CHOICES = {"CODE": "RIG_COMMAND", "OP": "RIG_PARAM_REQUEST", "RESULT": "RIG_PARAM_ACK",
           "STATE": "RIG_STATUS"}
ACCESS_WORDS = {"RW": "IDLE/ARMED", "IDLE": "IDLE only", "RO": "read-only"}


def close(a: float, b: float) -> bool:
    return math.isclose(a, b, rel_tol=1e-12, abs_tol=1e-12)


def main(dump_exe: str, dbc_path: str, protocol_md: str) -> int:
    out = subprocess.run([dump_exe], capture_output=True, text=True, check=True).stdout
    rows = [line.split() for line in out.splitlines()]
    c_version = [int(r[1]) for r in rows if r[0] == "version"]
    c_params = {r[1]: (int(r[2]), r[3], int(r[5]), int(r[6])) for r in rows if r[0] == "param"}
    c_scope = {r[1]: r[4] for r in rows if r[0] == "param"}
    c_plant = {r[1]: (float(r[2]), float(r[3])) for r in rows if r[0] == "plant"}
    c_frames = {r[1]: (int(r[2]), int(r[3])) for r in rows if r[0] == "frame"}
    c_choices = {(r[1], r[2]): int(r[3]) for r in rows if r[0] == "choice"}
    db = cantools.database.load_file(dbc_path, strict=True)
    bad: list[str] = []

    if c_version != [int(m.group(1)) for m in [re.fullmatch(r"ilcrig-rig-(\d+)", db.version or "")]
                     if m]:
        bad.append(f"DBC VERSION {db.version!r} is not 'ilcrig-rig-<RIG_PROTO_VERSION>' "
                   f"(RIG_PROTO_VERSION {c_version})")

    for msg_name in ("RIG_PARAM_REQUEST", "RIG_PARAM_ACK"):
        sigs = {s.name: s for s in db.get_message_by_name(msg_name).signals if s.multiplexer_ids}
        for name in sorted(set(sigs) - set(c_params)):
            bad.append(f"{msg_name}.{name}: in the DBC, not in rig_proto_params.h")
        for name, (pid, _access, lo, hi) in c_params.items():
            s = sigs.get(name)
            if s is None:
                bad.append(f"{msg_name}.{name}: in rig_proto_params.h, not in the DBC")
                continue
            if s.multiplexer_ids != [pid]:
                bad.append(f"{msg_name}.{name}: PARAM_ID {pid} in C, {s.multiplexer_ids} in the DBC")
            if not (close(s.minimum, lo * s.scale) and close(s.maximum, hi * s.scale)):
                bad.append(f"{msg_name}.{name}: range [{lo * s.scale:.12g}|{hi * s.scale:.12g}] "
                           f"in C, [{s.minimum:.12g}|{s.maximum:.12g}] in the DBC")

    req = {s.name: s for s in db.get_message_by_name("RIG_PARAM_REQUEST").signals}
    for key, name in SHARED.items():
        if key not in c_plant or name not in req:
            bad.append(f"plant key {key} or parameter {name} missing")
            continue
        s, (lo, hi) = req[name], c_plant[key]
        if not (close(lo, s.minimum) and close(hi, s.maximum)):
            bad.append(f"plant key {key}: range [{lo:.12g}, {hi:.12g}], DBC {name} "
                       f"[{s.minimum:.12g}|{s.maximum:.12g}]")

    for name, (fid, length) in c_frames.items():
        m = db.get_message_by_name(name)
        if (m.frame_id, m.length) != (fid, length):
            bad.append(f"{name}: id 0x{fid:03X} length {length} in C, "
                       f"0x{m.frame_id:03X} {m.length} in the DBC")
    if len(c_frames) != len(db.messages):
        bad.append(f"{len(c_frames)} frames in C, {len(db.messages)} in the DBC")

    def layout(m: cantools.database.Message) -> list[tuple]:
        return [(s.name, s.start, s.length, s.byte_order, s.is_signed, s.scale, s.offset,
                 s.minimum, s.maximum, s.unit) for s in m.signals] + [m.length]

    for m in db.messages:
        kind = re.fullmatch(r"(RIG_[A-Z]+)_([2-9])", m.name)
        if kind is None:
            continue
        first = db.get_message_by_name(kind.group(1))
        if m.frame_id != first.frame_id + 0x100 * (int(kind.group(2)) - 1):
            bad.append(f"{m.name}: id 0x{m.frame_id:03X}, not {kind.group(1)}'s "
                       f"0x{first.frame_id:03X} + 0x100 * {int(kind.group(2)) - 1}")
        if layout(m) != layout(first):
            bad.append(f"{m.name}: its layout is not {kind.group(1)}'s")
        if (m.senders, m.receivers) != (first.senders, first.receivers):
            bad.append(f"{m.name}: sender or receivers are not {kind.group(1)}'s")
    for sig, msg_name in CHOICES.items():
        dbc = {str(v): int(k) for k, v in db.get_message_by_name(msg_name)
               .get_signal_by_name(sig).choices.items()}
        c = {n: v for (s, n), v in c_choices.items() if s == sig}
        if dbc != c:
            bad.append(f"{msg_name}.{sig}: value table {c} in C, {dbc} in the DBC")

    # worst-case bus load: the C figure against one from the DBC's lengths,
    # cycle times and counter pages (frame bits: Davis et al. 2007)
    def frame_bits(n: int) -> int:
        return 47 + 8 * n + (34 + 8 * n - 1) // 4

    def msg(name: str) -> cantools.database.Message:
        return db.get_message_by_name(name)

    # every page the DBC's multiplexer has; page 5 (FAULTS_EXT) only with 2 axes or more
    all_pages = len({i for s in msg("RIG_COUNTERS").signals for i in (s.multiplexer_ids or [])})
    c_loads = [tuple(int(x) for x in r[1:]) for r in rows if r[0] == "busload"]
    for rate, axes, valve, force, accel, bits in c_loads:
        pages = all_pages if axes > 1 else all_pages - 1
        periodic2 = sum(2 * (1000 // msg(n).cycle_time) * frame_bits(msg(n).length) * k
                        for n, k in (("RIG_STATUS", 1), ("RIG_COUNTERS", pages),
                                     ("RIG_HEARTBEAT", 1)))
        streams = [("RIG_DRIVE", axes), ("RIG_RESPONSE", axes), ("RIG_VALVE", valve),
                   ("RIG_FORCE", force), ("RIG_ACCEL", accel)]
        two_s = sum(k * frame_bits(msg(n).length) * rate for n, k in streams) + periodic2
        if bits != (two_s + 1) // 2:
            bad.append(f"bus load at {rate} Hz, {axes} axes, valve {valve}, force {force}, "
                       f"accel {accel}: {bits} bit/s in C, {(two_s + 1) // 2} from the DBC")
    if not c_loads:
        bad.append("dump_tables printed no bus load")

    doc = open(protocol_md, encoding="utf-8").read()
    doc_rows = {m.group(2): (int(m.group(1)), m.group(3)) for m in
                re.finditer(r"^\| (\d+) \| ([A-Z_]+) \| [^|]+ \| [^|]+ \| ([^|]+) \|$", doc, re.M)}
    for name, (pid, access, _lo, _hi) in c_params.items():
        row = doc_rows.get(name)
        if (row is None or row[0] != pid or ACCESS_WORDS[access] not in row[1]
                or (c_scope[name] == "AX") != ("per axis" in row[1])):
            bad.append(f"PROTOCOL.md: PARAM_ID table row of {name} (id {pid}, "
                       f"{ACCESS_WORDS[access]!r}, scope {c_scope[name]}): {row}")
    if set(doc_rows) != set(c_params):
        bad.append(f"PROTOCOL.md: PARAM_ID table rows {sorted(doc_rows)}")

    for line in bad:
        print(f"check_dbc: {line}")
    if bad:
        return 1
    print(f"check_dbc: {len(c_params)} parameters, {len(SHARED)} shared plant ranges, "
          f"{len(c_frames)} frames, {len(c_choices)} value-table entries, {len(c_loads)} bus "
          f"loads and version "
          f"{c_version[0]} agree with {dbc_path} and {protocol_md}")
    return 0


if __name__ == "__main__":
    if len(sys.argv) != 4:
        sys.exit(__doc__)
    sys.exit(main(*sys.argv[1:]))
