"""Bad inputs across the commands: exit 2, one line naming the file or option, nothing touched.

Every case runs ``ilcrig`` in-process in a fresh copy of one workspace (good
files, bad files, an unmarked directory, a marked report, a symbolic link...)
and asserts: the exit status (2, never 3: no case may reach the bus), exactly
one line on stderr that matches the case's pattern (which names the file or
the option), and that every path of the workspace -- outputs included -- is
as it was, byte for byte and mode for mode.
"""

from __future__ import annotations

import json
import os
import re
import shutil
import zipfile
from pathlib import Path

import numpy as np
import pytest
from scipy import signal

from ilcrig import _files, arx, cli, io, multiaxis

RATE = 1000.0
BUS = ["--interface", "virtual", "--channel", "ilcrig-bad-input-no-target", "--timeout", "0.2"]


def _model(**changes):
    d = arx.ArxModel(a=[1.0, -0.5], b=[0.5], nk=1, rate_hz=RATE).to_dict()
    d.update(changes)
    return d


def _rpc(path, edit=None, extra=b""):
    io.write_signal(path, 3 * np.sin(np.arange(1000) / 30.0), RATE)
    raw = bytearray(path.read_bytes())
    if edit:
        keys = list(io.read_rpc_header(path))
        for key, value in edit.items():
            i = keys.index(key) * 128
            if value is None:  # make it a copy of the record before (a repeated keyword)
                raw[i : i + 128] = raw[i - 128 : i]
            else:
                raw[i + 32 : i + 128] = value.encode().ljust(96, b"\0")
    path.write_bytes(bytes(raw) + extra)


@pytest.fixture(scope="module")
def template(tmp_path_factory):
    ws = tmp_path_factory.mktemp("ws")
    t = np.arange(1000) / RATE
    ref = 3 * np.sin(2 * np.pi * 2 * t)
    io.write_signal(ws / "ref.csv", ref, RATE)
    io.write_signal(ws / "zeros.csv", np.zeros(1000), RATE)
    u = np.random.default_rng(0).normal(0, 1, 400)
    io.write_signal(ws / "u.csv", u, RATE)
    io.write_signal(ws / "y.csv", np.convolve(u, [0, 0.5, 0.3])[:400], RATE)
    io.write_signal(ws / "short.csv", u[:100], RATE)
    io.write_signal(ws / "y500.csv", u, 500.0)
    io.write_signal(ws / "yshort.csv", u[:350], RATE)
    io.write_signal(ws / "force.csv", ref, RATE, name="force", unit="N")
    io.write_signal(ws / "vel.csv", ref, RATE, name="velocity", unit="mm")
    text = (ws / "vel.csv").read_text().replace("velocity_mm", "velocity_mm_s")
    (ws / "vel.csv").write_text(text)
    io.write_channels(ws / "two.csv", [io.Channel(ref, RATE, "a", "mm"), io.Channel(ref, RATE, "b", "mm")])
    (ws / "dup.csv").write_text((ws / "two.csv").read_text().replace("b_mm", "a_mm", 1))
    (ws / "bom_force.csv").write_bytes(b"\xef\xbb\xbf" + (ws / "force.csv").read_bytes())
    io.write_signal(ws / "ok.npz", ref, RATE)
    (ws / "trunc.npz").write_bytes((ws / "ok.npz").read_bytes()[:300])
    np.save(ws / "arr.npy", ref)
    (ws / "arr.npy").rename(ws / "renamed.npz")
    np.savez(ws / "complex.npz", rate_hz=RATE, displacement_mm=ref + 1j)
    with zipfile.ZipFile(ws / "extra.npz", "w") as z:
        z.writestr("readme.txt", "not an array")
    _rpc(ws / "ok.rsp")
    (ws / "trunc.rsp").write_bytes((ws / "ok.rsp").read_bytes()[:-100])
    _rpc(ws / "extra.rsp", extra=b"\0" * 4096)
    _rpc(ws / "ppg.rsp", {"PTS_PER_GROUP": "999"})
    _rpc(ws / "dupkey.rsp", {"CHANNELS": None})
    _rpc(ws / "unitN.rsp", {"UNITS.CHAN_1": "N"})
    _rpc(ws / "tinydt.rsp", {"DELTA_T": "1e-320"})
    _rpc(ws / "hugeblocks.rsp", {"NUM_HEADER_BLOCKS": "99999999999"})
    _rpc(ws / "scale0.rsp", {"SCALE.CHAN_1": "0"})
    _rpc(ws / "scalebig.rsp", {"SCALE.CHAN_1": "1e308"})
    _rpc(ws / "chan9.rsp", {"DESC.CHAN_1": "x"})
    raw = bytearray((ws / "chan9.rsp").read_bytes())
    i = list(io.read_rpc_header(ws / "chan9.rsp")).index("DESC.CHAN_1") * 128
    raw[i : i + 32] = b"DESC.CHAN_9".ljust(32, b"\0")
    (ws / "chan9.rsp").write_bytes(bytes(raw))
    models = {
        "model.json": _model(),
        "m_trusted1.json": _model(trusted_hz=[5.0]),
        "m_vfit_list.json": _model(validation_fit=[99.0]),
        "m_nk15.json": _model(nk=1.5),
        "m_nkstr.json": _model(nk="2"),
        "m_a0.json": _model(a=[2.0, -0.5]),
        "m_unstable.json": _model(a=[1.0, -1.5]),
        "m_bzero.json": _model(b=[0.0]),
        "m_na.json": _model(na=3),
        "m_rate0.json": _model(rate_hz=0),
        "m_alist.json": _model(a=[[1.0], [-0.5]]),
        "m_bigdelay.json": _model(nk=200),
        "m_rate500.json": _model(rate_hz=500.0),
        "m_bool.json": _model(nk=True),
        "m_trusted_hi.json": _model(trusted_hz=[1.0, 900.0]),
        "m_list.json": [1, 2, 3],
    }
    # multi-axis: a 2 x 2 identification record (2 experiments of 3 x 0.25 s) and its model
    u2, desc = multiaxis.identification_drives(2, RATE, period_s=0.25, periods=3, band_hz=(4.0, 200.0))
    y2 = np.column_stack([u2[:, 0] + 0.3 * u2[:, 1], 2.0 * u2[:, 1] - 0.2 * u2[:, 0]])
    io.write_channels(ws / "id2.csv", [io.Channel(u2[:, j], RATE, f"axis{j + 1}", "mm") for j in range(2)])
    io.write_channels(ws / "resp2.csv", [io.Channel(y2[:, 0], RATE, "f", "kN"), io.Channel(y2[:, 1], RATE, "g", "m/s2")])
    mimo_model = multiaxis.model_record(multiaxis.identify(u2, y2, RATE, inputs=("axis1_mm", "axis2_mm"), outputs=("f_kN", "g_m/s2")), desc)
    models["mimo.json"] = mimo_model
    models["m_mimo_noh.json"] = {k: v for k, v in mimo_model.items() if k != "h_re"}
    for name, d in models.items():
        (ws / name).write_text(json.dumps(d))
    (ws / "m_nan.json").write_text(json.dumps(_model()).replace('"noise_std": 0.0', '"noise_std": NaN'))
    (ws / "m_dup.json").write_text(json.dumps(_model())[:-1] + ', "nk": 3}')
    (ws / "m_bad.json").write_text('{"na": 1,\n "nb": 1\n "nk": 1}')
    (ws / "m_deep.json").write_text("[" * 100000 + "]" * 100000)
    # a file-based rig loop (ilcrig iterate) started on ref.csv, and responses
    # to its drive-0 that do not fit it
    assert cli.main(["iterate", str(ws / "ref.csv"), "--model", str(ws / "model.json"),
                     "--dir", str(ws / "itrun")]) == 0
    d0 = io.read_signal(ws / "itrun" / "drive-0.csv").samples
    y = signal.lfilter([0.0, 0.5], [1.0, -0.5], d0)
    io.write_signal(ws / "it_ok.csv", y, RATE)
    io.write_signal(ws / "it_short.csv", y[:900], RATE)
    io.write_signal(ws / "it_rate.csv", y, 1001.7)
    io.write_signal(ws / "it_force.csv", y, RATE, name="force", unit="N")
    io.write_signal(ws / "it_ok.rsp", y, RATE)
    (ws / "it_trunc.rsp").write_bytes((ws / "it_ok.rsp").read_bytes()[:-600])
    rows = (ws / "it_ok.csv").read_text().splitlines()
    rows[501] = rows[501].split(",")[0] + ",nan"  # line 502: sample 500
    (ws / "it_nan.csv").write_text("\n".join(rows) + "\n")
    io.write_signal(ws / "it_delay.csv", np.concatenate([np.zeros(20), y[:-20]]), RATE)
    (ws / "keep").mkdir()
    (ws / "keep" / "keep.txt").write_text("x\n")
    (ws / "notes.txt").write_text("my notes\n")
    with _files.transaction() as tx:
        (tx.directory(ws / "run", "run") / "drive_0.csv").write_text("x")
        (tx.directory(ws / "rep", "report") / "index.html").write_text("<html></html>")
    shutil.copy(ws / "ref.csv", ws / "rep" / "ref.csv")
    os.symlink("keep", ws / "linkdir")
    (ws / "target.csv").write_text("old\n")
    os.symlink("target.csv", ws / "link.csv")
    (ws / "adir.csv").mkdir()
    (ws / "d.csv").write_text("an older drive\n")
    return ws


def _snapshot(root: Path) -> dict:
    out = {}
    for dirpath, dirnames, filenames in os.walk(root):
        for n in dirnames + filenames:
            p = Path(dirpath) / n
            st = os.lstat(p)
            if p.is_symlink():
                data = ("link", os.readlink(p))
            elif p.is_dir():
                data = ("dir",)
            else:
                data = ("file", p.read_bytes())
            out[str(p.relative_to(root))] = (st.st_mode, data)
    return out


C = pytest.param

CASES = [
    # ---------------------------------------------------------------- stimulus
    C(["stimulus", "pink", "--duration", "1e12", "-o", "p.csv"], r"--duration 1e\+12 s at 1000 Hz is 1e\+15 samples; at most", id="stimulus-huge-duration"),
    C(["stimulus", "pink", "--duration", "nan", "-o", "p.csv"], r"--duration must be finite", id="stimulus-nan-duration"),
    C(["stimulus", "pink", "--duration", "-1", "-o", "p.csv"], r"--duration must be > 0", id="stimulus-negative-duration"),
    C(["stimulus", "pink", "--duration", "0.002", "-o", "p.csv"], r"--duration 0\.002 s at 1000 Hz is 2 samples; at least 4", id="stimulus-too-short"),
    C(["stimulus", "pink", "--rate", "inf", "-o", "p.csv"], r"--rate must be finite", id="stimulus-inf-rate"),
    C(["stimulus", "pink", "--rate", "fast", "-o", "p.csv"], r"--rate must be a number, got 'fast'", id="stimulus-rate-word"),
    C(["stimulus", "pink", "--band", "0.5:600", "-o", "p.csv"], r"--band must satisfy 0 <= lo < hi <= rate/2 = 500 Hz", id="stimulus-band-above-nyquist"),
    C(["stimulus", "pink", "--band", "100:10", "-o", "p.csv"], r"--band must satisfy", id="stimulus-band-reversed"),
    C(["stimulus", "pink", "--band", "nan:10", "-o", "p.csv"], r"--band must be LO:HI", id="stimulus-band-nan"),
    C(["stimulus", "pink", "--band", "10", "-o", "p.csv"], r"--band must be LO:HI", id="stimulus-band-one-number"),
    C(["stimulus", "road", "--band", "0:100", "-o", "p.csv"], r"--band LO must be > 0 for road", id="stimulus-road-band-from-0"),
    C(["stimulus", "multisine", "--duration", "1", "--band", "0:0.5", "-o", "p.csv"], r"--band 0:0\.5 holds no frequency line of a 1 s multisine", id="stimulus-band-without-lines"),
    C(["identify", "--signal", "2", *BUS], r"--signal needs --stimulus or --drive", id="identify-signal-without-file"),
    C(["stimulus", "pink", "--rms", "0", "-o", "p.csv"], r"--rms must be > 0", id="stimulus-rms-zero"),
    C(["stimulus", "pink", "--seed", "-1", "-o", "p.csv"], r"--seed must be an integer >= 0", id="stimulus-seed-negative"),
    C(["stimulus", "pink", "--seed", "1.5", "-o", "p.csv"], r"--seed must be an integer, got '1\.5'", id="stimulus-seed-fraction"),
    C(["stimulus", "pink", "--speed", "30", "-o", "p.csv"], r"--speed cannot be used with pink", id="stimulus-speed-not-road"),
    C(["stimulus", "road", "--road-class", "Z", "-o", "p.csv"], r"--road-class: invalid choice: 'Z'", id="stimulus-road-class"),
    C(["stimulus", "sine", "-o", "p.csv"], r"invalid choice: 'sine'", id="stimulus-unknown-kind"),
    C(["stimulus", "pink"], r"the following arguments are required: -o/--output", id="stimulus-no-output"),
    C(["stimulus", "pink", "-o", "p.txt"], r"p\.txt: -o writes a signal; its name must end in \.csv", id="stimulus-output-txt"),
    C(["stimulus", "pink", "-o", "p.json"], r"p\.json: -o writes a signal", id="stimulus-output-json"),
    C(["stimulus", "pink", "-o", "nodir/p.csv"], r"nodir/p\.csv: directory nodir does not exist", id="stimulus-output-no-directory"),
    C(["stimulus", "pink", "-o", "adir.csv"], r"adir\.csv: is a directory; refusing to replace it", id="stimulus-output-is-directory"),
    C(["stimulus", "pink", "-o", "link.csv"], r"link\.csv: is a symbolic link; refusing to replace it", id="stimulus-output-symlink"),
    C(["stimulus", "pink", "--duration", "1_0", "-o", "p.csv"], r"--duration must be a number, got '1_0'", id="stimulus-duration-underscore"),
    # ---------------------------------------------------------------- play
    C(["play", "missing.csv", "-o", "y.csv", *BUS], r"missing\.csv: no such file", id="play-missing-drive"),
    C(["play", "ref.csv", "-o", "y.txt", *BUS], r"y\.txt: -o writes a signal", id="play-output-extension"),
    C(["play", "ref.csv", "-o", "ref.csv", *BUS], r"-o ref\.csv is also an input", id="play-output-is-input"),
    C(["play", "ref.csv", "-o", "y.csv", "--node", "0"], r"--node must be an integer in 1\.\.31, got 0", id="play-node-0"),
    C(["play", "ref.csv", "-o", "y.csv", "--node", "32"], r"--node must be an integer in 1\.\.31, got 32", id="play-node-32"),
    C(["play", "ref.csv", "-o", "y.csv", "--timeout", "0"], r"--timeout must be in \(0, 3600\]", id="play-timeout-zero"),
    C(["play", "ref.csv", "-o", "y.csv", "--timeout", "nan"], r"--timeout must be finite", id="play-timeout-nan"),
    C(["play", "ref.csv", "-o", "y.csv", "--heartbeat-timeout-ms", "5"], r"--heartbeat-timeout-ms must be an integer in 10\.\.60000", id="play-heartbeat-range"),
    C(["play", "ref.csv", "-o", "y.csv", "--interface", "bogus"], r"--interface 'bogus' is not a python-can interface", id="play-unknown-interface"),
    C(["play", "force.csv", "-o", "y.csv", *BUS], r"force\.csv: channel 'force_N' has unit 'N', which is not a length", id="play-force-unit"),
    C(["play", "bom_force.csv", "-o", "y.csv", *BUS], r"bom_force\.csv: channel 'force_N' has unit 'N'", id="play-bom-force-unit"),
    C(["play", "vel.csv", "-o", "y.csv", *BUS], r"vel\.csv: channel 'velocity_mm_s' has unit 's'", id="play-velocity-unit"),
    C(["play", "two.csv", "-o", "y.csv", *BUS], r"two\.csv: has 2 channels", id="play-two-channels"),
    C(["play", "two.csv", "--signal", "3", "-o", "y.csv", *BUS], r"two\.csv: no channel 3", id="play-no-channel-3"),
    C(["play", "dup.csv", "--signal", "a", "-o", "y.csv", *BUS], r"dup\.csv: channels 1 and 2 are both named 'a", id="play-duplicate-columns"),
    C(["play", "unitN.rsp", "-o", "y.csv", *BUS], r"unitN\.rsp: channel 'displacement_N' has unit 'N'", id="play-rpc-unit"),
    # ---------------------------------------------------------------- identify
    C(["identify", "--drive", "u.csv"], r"needs both --drive and --response", id="identify-drive-only"),
    C(["identify", "--drive", "u.csv", "--response", "y.csv", "--stimulus", "u.csv"], r"--stimulus cannot be used with --drive/--response", id="identify-stimulus-offline"),
    C(["identify", "--drive", "u.csv", "--response", "y.csv", "--duration", "5"], r"--duration cannot be used with --drive/--response", id="identify-duration-offline"),
    C(["identify", "--drive", "u.csv", "--response", "y.csv", "--channel", "vcan0"], r"--channel cannot be used with --drive/--response", id="identify-bus-offline"),
    C(["identify", "--drive", "u.csv", "--response", "y.csv", "-o", "m.csv"], r"m\.csv: -o writes a JSON model; its name must end in \.json", id="identify-output-csv"),
    C(["identify", "--drive", "u.csv", "--response", "y.csv", "--max-delay", "41"], r"--max-delay must be an integer in 0\.\.40", id="identify-max-delay-41"),
    C(["identify", "--drive", "u.csv", "--response", "y.csv", "--max-delay", "-1"], r"--max-delay must be an integer in 0\.\.40", id="identify-max-delay-negative"),
    C(["identify", "--drive", "short.csv", "--response", "short.csv"], r"short\.csv: has 100 samples; na=10, nb=10, nk=10 need at least 300", id="identify-record-too-short"),
    C(["identify", "--drive", "u.csv", "--response", "y500.csv"], r"y500\.csv: sample rate 500 Hz differs from the expected 1000 Hz", id="identify-rate-mismatch"),
    C(["identify", "--drive", "u.csv", "--response", "yshort.csv"], r"yshort\.csv: has 350 samples, the drive u\.csv has 400", id="identify-length-mismatch"),
    C(["identify", "--response-signal", "1", *BUS], r"--response-signal needs --response", id="identify-response-signal-alone"),
    C(["identify", "--stimulus", "force.csv", *BUS], r"force\.csv: channel 'force_N'", id="identify-stimulus-checked-before-bus"),
    C(["identify", "--drive", "u.csv", "--response", "y.csv", "-o", "u.json", "--signal", "x"], r"u\.csv: no channel named 'x'", id="identify-unknown-channel"),
    # ---------------------------------------------------------------- correct: options
    C(["correct", "ref.csv", "--model", "model.json", "--offline", "-o", "o.csv", "--iterations", "2"], r"--iterations cannot be used with --offline", id="correct-offline-iterations"),
    C(["correct", "ref.csv", "--model", "model.json", "--offline", "-o", "o.csv", "--target-fit", "99"], r"--target-fit cannot be used with --offline", id="correct-offline-target-fit"),
    C(["correct", "ref.csv", "--model", "model.json", "--offline", "-o", "o.csv", "--node", "2"], r"--node cannot be used with --offline", id="correct-offline-node"),
    C(["correct", "ref.csv", "--model", "model.json", "-o", "o.csv", "--iterations", "-1"], r"--iterations must be an integer in 0\.\.1000, got -1", id="correct-iterations-negative"),
    C(["correct", "ref.csv", "--model", "model.json", "-o", "o.csv", "--iterations", "1001"], r"--iterations must be an integer in 0\.\.1000", id="correct-iterations-huge"),
    C(["correct", "ref.csv", "--model", "model.json", "-o", "o.csv", "--iterations", "1.5"], r"--iterations must be an integer, got 1\.5", id="correct-iterations-fraction"),
    C(["correct", "ref.csv", "--model", "model.json", "--offline", "-o", "o.csv", "--model-iterations", "nan"], r"--model-iterations must be an integer, got nan", id="correct-model-iterations-nan"),
    C(["correct", "ref.csv", "--model", "model.json", "-o", "o.csv", "--target-fit", "150"], r"--target-fit must be in \(0, 100\], got 150", id="correct-target-fit-150"),
    C(["correct", "ref.csv", "--model", "model.json", "-o", "o.csv", "--target-fit", "0"], r"--target-fit must be in \(0, 100\]", id="correct-target-fit-0"),
    C(["correct", "ref.csv", "--model", "model.json", "-o", "o.csv", "--target-fit", "nan"], r"--target-fit must be finite", id="correct-target-fit-nan"),
    C(["correct", "ref.csv", "--model", "model.json", "--offline", "-o", "o.csv", "--gain", "0"], r"--gain must be > 0", id="correct-gain-0"),
    C(["correct", "ref.csv", "--model", "model.json", "--offline", "-o", "o.csv", "--gain=-inf"], r"--gain must be finite", id="correct-gain-inf"),
    C(["correct", "ref.csv", "--model", "model.json", "--offline"], r"the following arguments are required: -o/--output", id="correct-no-output"),
    # ---------------------------------------------------------------- correct: outputs
    C(["correct", "ref.csv", "--model", "model.json", "--offline", "-o", "drive.json"], r"drive\.json: -o writes a drive signal", id="correct-output-json"),
    C(["correct", "ref.csv", "--model", "model.json", "--offline", "-o", "o.csv", "--summary", "s.csv"], r"s\.csv: --summary writes a JSON summary", id="correct-summary-csv"),
    C(["correct", "ref.csv", "--model", "model.json", "--offline", "-o", "o.csv", "--summary", "nodir/s.json"], r"nodir/s\.json: directory nodir does not exist", id="correct-summary-no-directory"),
    C(["correct", "ref.csv", "--model", "model.json", "--offline", "-o", "new.csv", "--report", "./new.csv"], r"-o and --report name the same path", id="correct-output-twice"),
    C(["correct", "ref.csv", "--model", "model.json", "--offline", "-o", "o.csv", "--report", "keep"], r"keep: is not a directory ilcrig wrote; refusing to replace it", id="correct-report-unmarked-dir"),
    C(["correct", "ref.csv", "--model", "model.json", "--offline", "-o", "o.csv", "--report", "notes.txt"], r"notes\.txt: is not a directory ilcrig wrote; refusing to replace it", id="correct-report-is-a-file"),
    C(["correct", "ref.csv", "--model", "model.json", "--offline", "-o", "o.csv", "--report", "run"], r"run: is an ilcrig run directory, not a report", id="correct-report-is-a-run"),
    C(["correct", "ref.csv", "--model", "model.json", "--offline", "-o", "o.csv", "--report", "linkdir"], r"linkdir: is a symbolic link; is not a directory ilcrig wrote", id="correct-report-symlink"),
    C(["correct", "ref.csv", "--model", "model.json", "--offline", "-o", "o.csv", "--report", "."], r"\.: is the current directory", id="correct-report-cwd"),
    C(["correct", "ref.csv", "--model", "model.json", "--offline", "-o", "rep/o.csv", "--report", "rep"], r"-o rep/o\.csv is inside --report rep", id="correct-output-inside-report"),
    C(["correct", "rep/ref.csv", "--model", "model.json", "--offline", "-o", "o.csv", "--report", "rep"], r"input rep/ref\.csv is inside --report rep", id="correct-input-inside-report"),
    C(["correct", "ref.csv", "--model", "model.json", "--offline", "-o", "model.json"], r"model\.json: -o writes a drive signal", id="correct-output-over-model"),
    C(["correct", "ref.csv", "--model", "model.json", "--offline", "-o", "o.csv", "--summary", "model.json"], r"--summary model\.json is also an input", id="correct-summary-over-model"),
    # ---------------------------------------------------------------- correct: model file
    C(["correct", "ref.csv", "--model", "missing.json", "--offline", "-o", "o.csv"], r"missing\.json: no such file", id="model-missing"),
    C(["correct", "ref.csv", "--model", "m_bad.json", "--offline", "-o", "o.csv"], r"m_bad\.json: line 3: invalid JSON", id="model-invalid-json"),
    C(["correct", "ref.csv", "--model", "m_deep.json", "--offline", "-o", "o.csv"], r"m_deep\.json: invalid JSON: nested too deeply", id="model-nested-too-deeply"),
    C(["correct", "ref.csv", "--model", "m_list.json", "--offline", "-o", "o.csv"], r"m_list\.json: is not a JSON object", id="model-not-an-object"),
    C(["correct", "ref.csv", "--model", "m_trusted1.json", "--offline", "-o", "o.csv"], r"m_trusted1\.json: trusted_hz must be null or \[lo, hi\]", id="model-trusted-one-element"),
    C(["correct", "ref.csv", "--model", "m_trusted_hi.json", "--offline", "-o", "o.csv"], r"m_trusted_hi\.json: trusted_hz\[1\] must be in \[1, 500\]", id="model-trusted-above-nyquist"),
    C(["correct", "ref.csv", "--model", "m_vfit_list.json", "--offline", "-o", "o.csv"], r"m_vfit_list\.json: validation_fit must be a number", id="model-validation-fit-list"),
    C(["correct", "ref.csv", "--model", "m_nk15.json", "--offline", "-o", "o.csv"], r"m_nk15\.json: nk must be an integer, got 1\.5", id="model-nk-fraction"),
    C(["correct", "ref.csv", "--model", "m_nkstr.json", "--offline", "-o", "o.csv"], r"m_nkstr\.json: nk must be an integer, got '2'", id="model-nk-string"),
    C(["correct", "ref.csv", "--model", "m_bool.json", "--offline", "-o", "o.csv"], r"m_bool\.json: nk must be an integer, got True", id="model-nk-bool"),
    C(["correct", "ref.csv", "--model", "m_a0.json", "--offline", "-o", "o.csv"], r"m_a0\.json: a must start with 1", id="model-a0"),
    C(["correct", "ref.csv", "--model", "m_alist.json", "--offline", "-o", "o.csv"], r"m_alist\.json: a\[0\] must be a number", id="model-a-nested"),
    C(["correct", "ref.csv", "--model", "m_unstable.json", "--offline", "-o", "o.csv"], r"m_unstable\.json: holds an unstable model \(a pole at \|z\| = 1\.5", id="model-unstable"),
    C(["correct", "ref.csv", "--model", "m_bzero.json", "--offline", "-o", "o.csv"], r"m_bzero\.json: b is all zero", id="model-b-zero"),
    C(["correct", "ref.csv", "--model", "m_na.json", "--offline", "-o", "o.csv"], r"m_na\.json: na is 3 but a gives 1", id="model-na-mismatch"),
    C(["correct", "ref.csv", "--model", "m_rate0.json", "--offline", "-o", "o.csv"], r"m_rate0\.json: rate_hz must be > 0", id="model-rate-zero"),
    C(["correct", "ref.csv", "--model", "m_nan.json", "--offline", "-o", "o.csv"], r"m_nan\.json: invalid JSON: NaN is not a JSON number", id="model-nan-literal"),
    C(["correct", "ref.csv", "--model", "m_dup.json", "--offline", "-o", "o.csv"], r"m_dup\.json: invalid JSON: key 'nk' appears twice", id="model-duplicate-key"),
    C(["correct", "ref.csv", "--model", "m_bigdelay.json", "--offline", "-o", "o.csv"], r"ref\.csv: has 1000 samples; na=1, nb=1, nk=200 need at least 2020", id="model-delay-exceeds-record"),
    C(["correct", "ref.csv", "--model", "m_rate500.json", "--offline", "-o", "o.csv"], r"ref\.csv: sample rate 1000 Hz differs from the expected 500 Hz", id="model-rate-differs"),
    # ---------------------------------------------------------------- correct: reference file
    C(["correct", "zeros.csv", "--model", "model.json", "--offline", "-o", "o.csv"], r"zeros\.csv: is all zeros", id="reference-all-zero"),
    C(["correct", "force.csv", "--model", "model.json", "--offline", "-o", "o.csv"], r"force\.csv: channel 'force_N' has unit 'N'", id="reference-force-unit"),
    C(["correct", "trunc.npz", "--model", "model.json", "--offline", "-o", "o.csv"], r"trunc\.npz: is not a valid \.npz archive", id="reference-truncated-npz"),
    C(["correct", "renamed.npz", "--model", "model.json", "--offline", "-o", "o.csv"], r"renamed\.npz: is a single \.npy array, not an \.npz archive", id="reference-npy-renamed"),
    C(["correct", "complex.npz", "--model", "model.json", "--offline", "-o", "o.csv"], r"complex\.npz: entry 'displacement_mm' holds complex numbers", id="reference-complex-npz"),
    C(["correct", "extra.npz", "--model", "model.json", "--offline", "-o", "o.csv"], r"extra\.npz: entry 'readme\.txt' is not a \.npy array", id="reference-npz-foreign-member"),
    C(["correct", "trunc.rsp", "--model", "model.json", "--offline", "-o", "o.csv"], r"trunc\.rsp: data section is truncated", id="reference-rpc-truncated"),
    C(["correct", "extra.rsp", "--model", "model.json", "--offline", "-o", "o.csv"], r"extra\.rsp: data section has \d+ bytes, the header describes", id="reference-rpc-extra-data"),
    C(["correct", "ppg.rsp", "--model", "model.json", "--offline", "-o", "o.csv"], r"ppg\.rsp: PTS_PER_GROUP 999 is not a multiple of PTS_PER_FRAME", id="reference-rpc-group-size"),
    C(["correct", "dupkey.rsp", "--model", "model.json", "--offline", "-o", "o.csv"], r"dupkey\.rsp: header keyword \S+ appears twice", id="reference-rpc-repeated-keyword"),
    C(["correct", "tinydt.rsp", "--model", "model.json", "--offline", "-o", "o.csv"], r"tinydt\.rsp: DELTA_T 1e-320 gives no usable rate", id="reference-rpc-tiny-delta-t"),
    C(["correct", "hugeblocks.rsp", "--model", "model.json", "--offline", "-o", "o.csv"], r"hugeblocks\.rsp: header is truncated", id="reference-rpc-huge-header"),
    C(["correct", "scale0.rsp", "--model", "model.json", "--offline", "-o", "o.csv"], r"scale0\.rsp: SCALE\.CHAN_1 is 0", id="reference-rpc-scale-zero"),
    C(["correct", "scalebig.rsp", "--model", "model.json", "--offline", "-o", "o.csv"], r"scalebig\.rsp: SCALE\.CHAN_1 1e\+308 makes the samples overflow", id="reference-rpc-scale-overflows"),
    C(["correct", "chan9.rsp", "--model", "model.json", "--offline", "-o", "o.csv"], r"chan9\.rsp: header keyword DESC\.CHAN_9 names a channel beyond CHANNELS 1", id="reference-rpc-channel-beyond"),
    # ---------------------------------------------------------------- multi-axis
    C(["stimulus", "road", "--axes", "4", "-o", "p.csv"], r"--axes cannot be used with road", id="mimo-stimulus-road-axes"),
    C(["stimulus", "multisine", "--axes", "2", "--duration", "5", "-o", "p.csv"], r"--duration cannot be used with multisine --axes", id="mimo-stimulus-duration"),
    C(["stimulus", "pink", "--axes", "2", "--period", "3", "-o", "p.csv"], r"--period is for multisine --axes", id="mimo-stimulus-pink-period"),
    C(["stimulus", "multisine", "--period", "5", "-o", "p.csv"], r"--period cannot be used without --axes", id="mimo-stimulus-period-single-axis"),
    C(["stimulus", "multisine", "--axes", "0", "-o", "p.csv"], r"--axes must be an integer in 1\.\.64, got 0", id="mimo-stimulus-axes-0"),
    C(["identify", "--drive", "two.csv", "--response", "two.csv", "--axes", "3", "-o", "m.json"], r"two\.csv: has 2 drive channels .*--axes says 3", id="mimo-identify-axes-count"),
    C(["identify", "--drive", "two.csv", "--response", "two.csv", "--axes", "2", "-o", "m.json"], r"two\.csv: .*is not 2 experiments of at least 3 periods", id="mimo-identify-not-periodic"),
    C(["identify", "--drive", "two.csv", "--response", "two.csv", "--signal", "a", "--signal", "a", "-o", "m.json"], r"two\.csv: channel 'a' is asked for twice", id="mimo-identify-signal-twice"),
    C(["identify", "--drive", "id2.csv", "--response", "resp2.csv", "--axes", "2", "--period", "0.3", "-o", "m.json"], r"id2\.csv: .*is not 2 experiments of at least 3 periods of 0\.3 s", id="mimo-identify-wrong-period"),
    C(["identify", "--drive", "id2.csv", "--response", "two.csv", "--axes", "2", "-o", "m.json"], r"two\.csv: has 1000 samples, the drive id2\.csv has 1500", id="mimo-identify-length"),
    C(["identify", "--drive", "u.csv", "--response", "y.csv", "--method", "h1", "-o", "m.json"], r"--method cannot be used without --axes", id="mimo-identify-method-single-axis"),
    C(["identify", "--axes", "2", "--duration", "5", *BUS, "-o", "m.json"], r"--duration cannot be used with --axes \(the built-in multi-axis stimulus", id="mimo-identify-on-the-bus-duration"),
    C(["identify", "--drive", "two.csv", "--response", "two.csv", "--axes", "2", "--measure", "accel", "-o", "m.json"], r"--measure cannot be used with --drive/--response", id="mimo-identify-measure-off-line"),
    C(["identify", "--measure", "accel", *BUS, "-o", "m.json"], r"--measure cannot be used without --axes", id="mimo-identify-measure-single-axis"),
    C(["correct", "two.csv", "--model", "mimo.json", "-o", "o.csv", *BUS], r"mimo\.json: is a multi-axis model of the responses \('f_kN'.* not a rig target's channels \(axis<a>_mm, axis<a>_m/s2\): correct it off-line", id="mimo-correct-on-the-bus-not-rig-channels"),
    C(["correct", "two.csv", "--model", "mimo.json", "--first-play-level", "0.5", "-o", "o.csv", *BUS], r"--first-play-level cannot be used with a multi-axis model", id="mimo-correct-on-the-bus-first-play-level"),
    C(["correct", "ref.csv", "--model", "mimo.json", "--offline", "-o", "o.csv"], r"ref\.csv: has channels .*pick them in order with --signal", id="mimo-correct-reference-channels"),
    C(["correct", "two.csv", "--model", "mimo.json", "--offline", "-o", "o.csv"], r"two\.csv: channel 'a_mm' is in 'mm'; the model's response 'f_kN' is in 'kN'", id="mimo-correct-reference-unit"),
    C(["correct", "two.csv", "--model", "mimo.json", "--offline", "--signal", "2", "--signal", "b", "-o", "o.csv"], r"two\.csv: channel 'b' is asked for twice", id="mimo-correct-signal-twice"),
    C(["correct", "two.csv", "--model", "mimo.json", "--offline", "--axes", "3", "-o", "o.csv"], r"mimo\.json: has 2 drives, --axes says 3", id="mimo-correct-axes"),
    C(["correct", "two.csv", "--model", "m_mimo_noh.json", "--offline", "-o", "o.csv"], r"m_mimo_noh\.json: MIMO model lacks key 'h_re'", id="mimo-correct-model-key"),
    C(["correct", "two.csv", "--model", "model.json", "--offline", "--signal", "a", "--signal", "b", "-o", "o.csv"], r"--signal is given 2 times; model\.json is a single-axis model", id="mimo-correct-siso-two-signals"),
    C(["correct", "ref.csv", "--model", "model.json", "--offline", "--axes", "2", "-o", "o.csv"], r"model\.json: is a single-axis model; --axes says 2", id="mimo-correct-siso-axes"),
    C(["play", "two.csv", "--signal", "a", "--signal", "b", "-o", "o.csv", *BUS], r"--signal is given 2 times; ilcrig play plays one axis \(N axes: identify --axes, correct\)", id="mimo-play-two-signals"),
    # ---------------------------------------------------------------- iterate (the file-based rig loop)
    C(["iterate", "--dir", "itrun", "--response", "it_short.csv"], r"it_short\.csv: .*900 samples.*1000", id="iterate-response-wrong-length"),
    C(["iterate", "--dir", "itrun", "--response", "it_rate.csv"], r"it_rate\.csv: .*1001\.7 Hz.*no ratio", id="iterate-response-wrong-rate"),
    C(["iterate", "--dir", "itrun", "--response", "it_force.csv"], r"it_force\.csv: .*(not a length|unit)", id="iterate-response-wrong-channel"),
    C(["iterate", "--dir", "itrun", "--response", "it_trunc.rsp"], r"it_trunc\.rsp: ", id="iterate-response-truncated-rpc"),
    C(["iterate", "--dir", "itrun", "--response", "it_nan.csv"], r"it_nan\.csv: line 502", id="iterate-response-nan-sample"),
    C(["iterate", "--dir", "itrun", "--response", "it_delay.csv"], r"it_delay\.csv: .*delay against drive-0\.csv is 2\d samples, the model's \d+", id="iterate-response-changed-delay"),
    C(["iterate", "ref.csv", "--model", "model.json", "--dir", "itrun2", "--window", "0.5:3"], r"--window 0\.5:3.*not inside the record", id="iterate-window-outside-record"),
    C(["iterate", "--dir", "keep", "--response", "it_ok.csv"], r"keep: .*(not a run directory|ilcrig)", id="iterate-dir-not-a-run"),
    C(["iterate", "--dir", "itrun", "--response", "nosuch.csv"], r"nosuch\.csv: ", id="iterate-response-missing"),
    # ---------------------------------------------------------------- demo
    C(["demo", "--duration", "nan"], r"--duration must be finite", id="demo-duration-nan"),
    C(["demo", "--report", "keep"], r"keep: is not a directory ilcrig wrote", id="demo-report-unmarked"),
    C(["demo", "--duration", "1e9"], r"--duration 1e\+09 s at 1000 Hz is 1e\+12 samples", id="demo-duration-huge"),
]


def test_the_table_is_large_enough():
    assert len(CASES) >= 60


@pytest.mark.parametrize("argv, pattern", CASES)
def test_bad_input(template, tmp_path, monkeypatch, capsys, argv, pattern):
    ws = tmp_path / "ws"
    shutil.copytree(template, ws, symlinks=True)
    monkeypatch.chdir(ws)
    monkeypatch.setenv("ILCRIG_TARGET", str(ws / "no-such-target"))  # the demo must not start one
    before = _snapshot(ws)
    rc = cli.main(argv)
    err = capsys.readouterr().err
    assert rc == 2, f"exit {rc}: {err}"
    assert err.count("\n") == 1 and err.endswith("\n"), f"not one line: {err!r}"
    assert err.startswith("ilcrig: error: ")
    assert re.search(pattern, err), f"{pattern!r} not in {err!r}"
    assert _snapshot(ws) == before, "a failed command changed the workspace"
