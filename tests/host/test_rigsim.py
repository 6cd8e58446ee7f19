"""build/rigsim: the core without a bus."""
from __future__ import annotations

import subprocess
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]
RIGSIM = ROOT / "build" / "rigsim"
DEFAULT = ROOT / "hil" / "plants" / "linear.ini"


def run(args, stdin=""):
    if not RIGSIM.is_file():
        pytest.fail(f"{RIGSIM} is missing: run `make build` first")
    return subprocess.run([str(RIGSIM), *args], input=stdin, capture_output=True, text=True)


def drive(n=500, rate=1000):
    t = np.arange(n) / rate
    x = 5.0 * np.sin(2 * np.pi * 2.0 * t)
    return "time_s,drive_mm\n" + "".join(f"{a:.6f},{b:.6f}\n" for a, b in zip(t, x))


def test_response_form_and_determinism():
    a = run(["--plant", str(DEFAULT)], drive())
    b = run(["--plant", str(DEFAULT)], drive())
    assert a.returncode == 0, a.stderr
    lines = a.stdout.splitlines()
    assert lines[0] == "time_s,displacement_mm"
    assert len(lines) == 501
    assert a.stdout == b.stdout  # bit for bit
    y = np.loadtxt(lines[1:], delimiter=",")
    assert np.max(np.abs(y[:, 1])) > 1.0  # it moves
    # every sample is a Q16.16 value, printed so that it round-trips exactly
    q = y[:, 1] * 65536
    assert np.max(np.abs(q - np.round(q))) < 1e-3


@pytest.mark.parametrize("text, where", [
    ("time_s,drive_mm\n0.000,1\n0.001,x\n", "line 3"),
    ("time_s,drive_mm\n0.000,1\n0.005,1\n", "sample 1"),
    ("time_s,drive_mm\n0.000,1\n0.001,500\n", "sample 1"),
    ("time,drive\n0.000,1\n", "line 1"),
    ("", "empty"),
])
def test_bad_drive_exit_2_no_output(text, where):
    p = run(["--plant", str(DEFAULT)], text)
    assert p.returncode == 2
    assert p.stdout == ""
    assert where in p.stderr and len(p.stderr.strip().splitlines()) == 1


def test_bad_plant_names_key_and_line(tmp_path):
    plant = tmp_path / "bad.ini"
    plant.write_text("# rig\nrate_hz = 1000\nvalve.dampingg = 0.3\n")
    p = run(["--plant", str(plant)], drive())
    assert p.returncode == 2 and p.stdout == ""
    assert "valve.dampingg" in p.stderr and ":3:" in p.stderr
    plant.write_text("controller.kp = 1e9\n")
    p = run(["--plant", str(plant)], drive())
    assert p.returncode == 2 and "controller.kp" in p.stderr and ":1:" in p.stderr


def test_dump_coefficients_is_the_board_header(tmp_path):
    """The dumped header compiles against the core and equals the conversion."""
    p = run(["--plant", str(DEFAULT), "--dump-coefficients", "--name", "board_coeffs"])
    assert p.returncode == 0, p.stderr
    (tmp_path / "board_coeffs.h").write_text(p.stdout)
    src = tmp_path / "check.c"
    src.write_text(
        '#include <string.h>\n#include "board_coeffs.h"\n#include "rig_params.h"\n'
        '#include "rig_coeffs.h"\n'
        "int main(int argc, char **argv) { rig_params_t p; rig_coeffs_t c; char e[256];\n"
        "  (void)argc; if (rig_params_load(&p, argv[1], e, sizeof e) || "
        "rig_params_to_coeffs(&p, &c, e, sizeof e)) return 3;\n"
        "  rig_coeffs_t b; memset(&b, 0, sizeof b); b = board_coeffs;\n"
        "  return memcmp(&b, &c, sizeof b) != 0; }\n")
    core = ROOT / "firmware" / "core"
    srcs = [str(core / f"rig_{m}.c") for m in
            ("fixed", "pid", "valve", "hydraulic", "actuator", "sensor", "limits",
             "loop", "busload", "specimen", "axes")]
    srcs += [str(p) for p in sorted((ROOT / "firmware" / "ports" / "common").glob("*.c"))
             if p.name != "rig_params.c"]
    exe = tmp_path / "check"
    cc = subprocess.run(["cc", "-std=c99", "-Wall", "-Werror", f"-I{tmp_path}", f"-I{core}",
                         f"-I{ROOT / 'firmware' / 'ports' / 'common'}",
                         f"-I{ROOT / 'firmware' / 'generated'}", str(src),
                         str(ROOT / "firmware" / "ports" / "common" / "rig_params.c"), *srcs,
                         "-lm", "-o", str(exe)], capture_output=True, text=True)
    assert cc.returncode == 0, cc.stderr
    assert subprocess.run([str(exe), str(DEFAULT)]).returncode == 0
