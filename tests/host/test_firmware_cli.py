"""Command lines of build/rigsim and build/rigtarget: usage errors are one line
naming the option and exit 2, --help prints the usage on stdout and exits 0,
and the usage agrees with each program's header comment and with README.md.

No bus is needed: every case here fails (or finishes) before a CAN socket is
opened."""
from __future__ import annotations

import math
import re
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
SOURCES = {"rigsim": ROOT / "firmware" / "ports" / "linux" / "rigsim.c",
           "rigtarget": ROOT / "firmware" / "ports" / "linux" / "rigtarget.c"}
OPTION = re.compile(r"(?<![\w-])--[a-z][a-z-]*")


def run(prog: str, *args: str) -> subprocess.CompletedProcess:
    exe = ROOT / "build" / prog
    if not exe.is_file():
        pytest.fail(f"{exe} is missing: run `make build` first")
    return subprocess.run([str(exe), *args], capture_output=True, text=True, timeout=30)


def usage_error(prog: str, args: list[str], *needles: str) -> None:
    p = run(prog, *args)
    assert p.returncode == 2, (args, p.returncode, p.stderr)
    assert p.stdout == ""
    lines = p.stderr.strip().splitlines()
    assert len(lines) == 1, p.stderr
    assert lines[0].startswith(f"{prog}: "), lines[0]
    for n in needles:
        assert n in lines[0], (n, lines[0])


@pytest.mark.parametrize("prog, option", [
    ("rigtarget", "--channel"), ("rigtarget", "--node"), ("rigtarget", "--plant"),
    ("rigtarget", "--rate"), ("rigtarget", "--inject"),
    ("rigsim", "--plant"), ("rigsim", "--rate"), ("rigsim", "--name"),
])
def test_missing_argument_as_last_word(prog, option):
    usage_error(prog, [option], f"option '{option}' requires an argument")


@pytest.mark.parametrize("prog", ["rigtarget", "rigsim"])
def test_unknown_option_and_stray_argument(prog):
    usage_error(prog, ["--bogus"], "'--bogus'")
    usage_error(prog, ["-x"], "'-x'")
    usage_error(prog, ["stray"], "'stray'")


@pytest.mark.parametrize("prog, option", [("rigtarget", "--free-run"), ("rigsim", "--valve"),
                                          ("rigsim", "--list-params")])
def test_flag_takes_no_argument(prog, option):
    usage_error(prog, [f"{option}=1"], f"'{option}'")


@pytest.mark.parametrize("args, needle", [
    (["--channel", "vcan0", "--node", "32"], "--node"),
    (["--channel", "vcan0", "--node", "x"], "--node"),
    (["--channel", "vcan0", "--rate", "100"], "--rate"),
    (["--channel", "vcan0", "--rate", "1000x"], "--rate"),
    (["--channel", "vcan0", "--inject", "drip:3"], "--inject"),
    (["--node", "2"], "--channel"),
    (["--channel", "vcan0", "--rt-priority", "100"], "--rt-priority"),
    (["--channel", "vcan0", "--rt-priority", "-1"], "--rt-priority"),
    (["--channel", "vcan0", "--rt-priority", "high"], "--rt-priority"),
    (["--channel", "vcan0", "--cpu", "x"], "--cpu"),
    (["--channel", "vcan0", "--cpu", "100000"], "--cpu"),
    (["--channel", "vcan0", "--free-run", "--rt-priority", "50"], "not --free-run"),
    (["--channel", "vcan0", "--free-run", "--rt-priority", "0"], "not --free-run"),
    (["--channel", "vcan0", "--cpu", "0", "--free-run"], "not --free-run"),
])
def test_rigtarget_bad_values(args, needle):
    usage_error("rigtarget", args, needle)


@pytest.mark.parametrize("args, needle", [(["--rate", "0"], "--rate"),
                                          (["--rate", "12q"], "--rate"),
                                          (["--rate", "100"], "--rate")])
def test_rigsim_bad_values(args, needle):
    usage_error("rigsim", args, needle)


@pytest.mark.parametrize("prog", ["rigtarget", "rigsim"])
@pytest.mark.parametrize("rate, bitrate, ok", [(5000, 500000, False), (2075, 500000, False),
                                               (2074, 500000, True), (5000, 1000000, False),
                                               (4297, 1000000, False), (4296, 1000000, True),
                                               (250, 125000, True)])
def test_a_bus_that_cannot_carry_the_rate_is_refused(prog, rate, bitrate, ok, tmp_path):
    """With target.bus_bitrate set, a rate whose worst-case bus load is above 60 %
    of it is refused at start-up (one line naming the key's line, exit 2);
    within it, the program goes on (rigtarget to its CAN socket, rigsim plays)."""
    plant = tmp_path / "bus.ini"
    plant.write_text(f"rate_hz = {rate}\n# the lab's bus\ntarget.bus_bitrate = {bitrate}\n")
    if prog == "rigtarget":
        p = run(prog, "--plant", str(plant), "--channel", "nonexistent-can9")
    else:
        exe = ROOT / "build" / prog
        p = subprocess.run([str(exe), "--plant", str(plant)], capture_output=True, text=True,
                           input=f"time_s,drive_mm\n0,0\n{1 / rate!r},0\n", timeout=30)
    if ok:
        assert "target.bus_bitrate" not in p.stderr, p.stderr
        assert p.returncode == (1 if prog == "rigtarget" else 0), p.stderr
    else:
        assert p.returncode == 2, p.stderr
        assert p.stdout == ""
        assert p.stderr.strip() == (
            f"{prog}: {plant}:3: target.bus_bitrate: the worst-case bus load at {rate} Hz, "
            f"{135 * rate + 19950} bit/s, is above 60 % of {bitrate} bit/s "
            "(can_dbc/PROTOCOL.md, Bus load)"), p.stderr


# 0.4 s of a 5 Hz, 5 mm sine at 1 kHz (the default rate)
SINE = "time_s,drive_mm\n" + "".join(
    f"{i / 1000!r},{5 * math.sin(2 * math.pi * 5 * i / 1000):.6f}\n" for i in range(400))


def rigsim(plant: Path, *args: str) -> subprocess.CompletedProcess:
    return subprocess.run([str(ROOT / "build" / "rigsim"), "--plant", str(plant), *args],
                          check=False, capture_output=True, text=True, input=SINE, timeout=30)


def test_axis1_keys_are_the_shared_keys_of_the_one_axis(tmp_path):
    """With one axis, axis1.<key> gives rigsim's output and coefficients bit for bit
    as the shared <key> does (and not the default's); rigtarget takes the plant and
    goes on to its CAN socket."""
    texts = {"axis1": "axis1.controller.kp = 0.004\naxis1.limits.stroke_mm = 90\n",
             "shared": "controller.kp = 0.004\nlimits.stroke_mm = 90\n",
             "default": "# nothing\n"}
    out = {}
    for name, text in texts.items():
        plant = tmp_path / f"{name}.ini"
        plant.write_text(text)
        played, dumped = rigsim(plant), rigsim(plant, "--dump-coefficients")
        assert played.returncode == 0 and dumped.returncode == 0, played.stderr + dumped.stderr
        out[name] = (played.stdout, dumped.stdout)
    assert out["axis1"] == out["shared"]
    assert out["axis1"][0] != out["default"][0] and out["axis1"][1] != out["default"][1]
    assert len(out["axis1"][0].splitlines()) == 401
    p = run("rigtarget", "--plant", str(tmp_path / "axis1.ini"), "--channel", "nonexistent-can9")
    assert p.returncode == 1, p.stderr
    assert "axis" not in p.stderr and "nonexistent-can9" in p.stderr, p.stderr


ONE_AXIS = "axes are parsed, but a single-axis conversion takes one (rig_params_to_target takes N)"


@pytest.mark.parametrize("prog", ["rigtarget", "rigsim"])
@pytest.mark.parametrize("text, message", [
    ("axes = 2\n", f"1: axes: 2 {ONE_AXIS}"),
    ("rate_hz = 1000\n\naxes = 4\naxis4.controller.kp = 0.001\n", f"3: axes: 4 {ONE_AXIS}"),
    ("axes = 5\n", "1: axes: 5 out of range [1, 4]"),
    ("axes = 0\n", "1: axes: 0 out of range [1, 4]"),
    ("axes = 1.5\n", "1: axes: 1.5 is not an integer"),
    ("axes = 2\n# the rear\naxis3.controller.kp = 0.003\n",
     "3: axis3.controller.kp: the plant has 2 axes"),
    ("axis3.controller.kp = 0.003\naxes = 2\n", "1: axis3.controller.kp: the plant has 2 axes"),
    ("axis2.controller.kp = 0.003\n", "1: axis2.controller.kp: the plant has 1 axis"),
    ("axes = 4\naxis0.valve.damping = 0.5\n", "2: axis0.valve.damping: the plant has 4 axes"),
    ("axes = 4\naxis5.valve.damping = 0.5\n", "2: axis5.valve.damping: the plant has 4 axes"),
    ("axis1.rate_hz = 500\n", "1: axis1.rate_hz: not a per-axis key"),
    ("axis1.target.heartbeat_timeout_ms = 50\n",
     "1: axis1.target.heartbeat_timeout_ms: not a per-axis key"),
    ("\naxis1.controller.kq = 1\n", "2: axis1.controller.kq: unknown key"),
    ("axis1.valve.damping = 0.3x\n", "1: axis1.valve.damping: bad number `0.3x`"),
    ("axis1.controller.kp = 3\n", "1: axis1.controller.kp: 3 out of range [0, 2]"),
    ("axis1.sensor.bits = 4\n", "1: axis1.sensor.bits: 4 out of range [8, 24] (or 0)"),
    ("axis1.controller.kp = 0.1\ncontroller.kp = 0.1\naxis1.controller.kp = 0.2\n",
     "3: axis1.controller.kp: repeated (first set on line 1)"),
])
def test_plant_file_axis_errors(prog, text, message, tmp_path):
    """`axes` and the axisN.<key> lines: one line naming the file, line and key as
    written, exit 2, from rigsim and rigtarget alike; a plant of axes > 1 is taken
    by both: rigtarget then fails only at its CAN channel (exit 1), rigsim wants
    one drive column per axis."""
    plant = tmp_path / "plant.ini"
    plant.write_text(text)
    if prog == "rigtarget":
        p = run(prog, "--plant", str(plant), "--channel", "nonexistent-can9")
    else:
        p = rigsim(plant)
    if prog == "rigtarget" and ONE_AXIS in message:
        # rigtarget runs N axes: the plant is taken, the channel is not there
        assert p.returncode == 1, p.stderr
        assert p.stderr.startswith("rigtarget: cannot open CAN channel nonexistent-can9: "), p.stderr
        return
    assert p.returncode == 2, p.stderr
    assert p.stdout == ""
    if prog == "rigsim" and ONE_AXIS in message:
        # rigsim plays N axes: the plant is taken, and the one-column drive is not
        n = message.split("axes: ")[1].split()[0]
        assert p.stderr == (f"rigsim: stdin: line 1: header must be `time_s,<name>_<unit>,...` "
                            f"with {n} drive columns (one per axis), got 1\n")
    else:
        assert p.stderr == f"{prog}: {plant}:{message}\n"


def header_comment(prog: str) -> str:
    text = SOURCES[prog].read_text()
    assert text.startswith("/*")
    return text[: text.index("*/")]


def readme_lines(prog: str) -> list[str]:
    """Command lines of `prog` in README.md's code blocks (with their indented
    continuation lines), without comments."""
    lines, fenced, cont = [], False, False
    for line in (ROOT / "README.md").read_text().splitlines():
        if line.startswith("```"):
            fenced, cont = not fenced, False
        elif fenced and line.startswith(f"build/{prog} "):
            lines.append(line.split("#", 1)[0])
            cont = True
        elif fenced and cont and line.startswith(" "):
            lines[-1] += " " + line.split("#", 1)[0].strip()
        else:
            cont = False
    return lines


@pytest.mark.parametrize("prog", ["rigtarget", "rigsim"])
@pytest.mark.parametrize("flag", ["--help", "-h"])
def test_help_is_the_documented_usage(prog, flag):
    p = run(prog, flag)
    assert p.returncode == 0, p.stderr
    assert p.stderr == ""
    assert p.stdout.startswith(f"usage: {prog} ")
    usage = set(OPTION.findall(p.stdout))
    assert "--help" in usage and len(usage) >= 5
    # the header comment shows the same command lines, option for option
    assert set(OPTION.findall(header_comment(prog))) >= usage
    usage_lines = [re.sub(r"^(usage:|\s+)\s*", "", ln) for ln in p.stdout.splitlines()]
    comment_lines = [ln.lstrip(" *") for ln in header_comment(prog).splitlines()]
    for ln in usage_lines:
        if ln.startswith(prog):
            squeezed = " ".join(ln.split())
            assert any(" ".join(c.split()).startswith(squeezed) for c in comment_lines), ln
    # README's command lines use every option but --help, and no other
    readme = set()
    for ln in readme_lines(prog):
        readme |= set(OPTION.findall(ln))
    assert readme == usage - {"--help"}, (readme, usage)
