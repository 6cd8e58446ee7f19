"""Command lines of build/rigsim and build/rigtarget: usage errors are one line
naming the option and exit 2, --help prints the usage on stdout and exits 0,
and the usage agrees with each program's header comment and with README.md.

No bus is needed: every case here fails (or finishes) before a CAN socket is
opened."""
from __future__ import annotations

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
