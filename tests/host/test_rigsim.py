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


# ---- multi-axis plants (issue 18): one drive column per axis

FOUR_POSTER = ROOT / "hil" / "plants" / "four-poster.ini"


def quiet_plant(tmp_path, src=FOUR_POSTER):
    """`src` with every sensor's noise and quantisation off (LVDTs, accelerometers)."""
    import re

    text = src.read_text()
    for key, val in (("sensor.noise_um_rms", "0"), ("sensor.bits", "0"),
                     ("specimen.accel_noise_m_s2_rms", "0"),
                     ("specimen.accel_resolution_m_s2", "0")):
        pat = re.compile(r"^(\s*" + re.escape(key) + r"\s*=).*$", re.MULTILINE)
        text = pat.sub(lambda m, v=val: m.group(1) + " " + v, text) if pat.search(text) \
            else text + f"\n{key} = {val}\n"
    out = tmp_path / src.name
    out.write_text(text)
    return out


def drive_axes(x, rate_hz=500.0):
    """A drive file of x, shape (n, axes), at rate_hz (four-poster.ini's 500 Hz)."""
    k = x.shape[1]
    head = "time_s," + ",".join(f"c{i + 1}_mm" for i in range(k)) + "\n"
    return head + "".join(f"{i / rate_hz:.4f}," + ",".join(f"{v:.6f}" for v in row) + "\n"
                          for i, row in enumerate(x))


@pytest.mark.parametrize("kind", ["sine", "multisine"])
def test_four_poster_matches_host_car(tmp_path, kind):
    """Driving platen 1 alone moves every corner's spindle as the host's car says.

    rigsim plays hil/plants/four-poster.ini (the host's MIDSIZE car on four
    linear.ini platens, sensors quiet); its platen positions are fed to
    ilcrig._fourposter.simulate_car, an independent model of the same car
    (exact ZOH of the linear part, Picard sweeps for the dampers' asymmetry),
    whose spindle accelerations must match rigsim's.
    """
    from ilcrig._fourposter import simulate_car

    rate_hz = 500.0  # four-poster.ini's (its bus carries the four spindle sensors at 500 Hz)
    assert f"rate_hz = {rate_hz:.0f}\n" in FOUR_POSTER.read_text()
    t = np.arange(4000) / rate_hz
    ramp = np.minimum(t, 1.0)
    if kind == "sine":
        x1 = 10 * np.sin(2 * np.pi * 1.5 * t) * ramp
    else:
        x1 = sum(2 * np.sin(2 * np.pi * f * t + f) for f in (0.7, 1.3, 2.9, 6.1, 11.3)) * ramp
    x = np.zeros((t.size, 4))
    x[:, 0] = x1
    p = run(["--plant", str(quiet_plant(tmp_path))], drive_axes(x))
    assert p.returncode == 0, p.stderr
    lines = p.stdout.splitlines()
    assert lines[0] == ("time_s,axis1_mm,axis2_mm,axis3_mm,axis4_mm,"
                        "accel1_m/s2,accel2_m/s2,accel3_m/s2,accel4_m/s2")
    y = np.loadtxt(lines[1:], delimiter=",")
    pos, acc = y[:, 1:5], y[:, 5:9]
    host = simulate_car(pos, rate_hz)
    fit = 100 * (1 - np.sum((acc - host) ** 2, axis=0) / np.sum(host ** 2, axis=0))
    rel = np.sqrt(np.mean(acc ** 2, axis=0) / np.mean(acc[:, 0] ** 2))
    print(f"{kind}: spindle fits {np.round(fit, 4)} %, rms / driven {np.round(rel, 4)}")
    assert np.all(fit >= 99.9)
    assert np.all(rel[1:] >= (0.01 if kind == "sine" else 0.002))
    # the held platens stay within the P loop's load error (< 0.1 mm)
    assert np.max(np.abs(pos[:, 1:])) < 0.1


def test_multi_axis_refusals(tmp_path):
    x = np.zeros((10, 4))
    for opt in ("--force", "--capacity", "--dump-coefficients"):
        p = run(["--plant", str(FOUR_POSTER), opt], drive_axes(x))
        assert p.returncode == 2 and p.stdout == ""
        assert p.stderr == (f"rigsim: {opt}: one axis only (the plant has 4 axes; the board "
                            "is single-axis)\n")
    # one column for four axes
    p = run(["--plant", str(FOUR_POSTER)], drive())
    assert p.returncode == 2 and p.stdout == ""
    assert "with 4 drive columns (one per axis), got 1" in p.stderr
    # the warp limit (50 mm on weights 1, -1, -1, 1): corners 1 and 2 apart by 51 mm
    x = np.zeros((40, 4))
    x[:, 0] = np.minimum(np.arange(40) * 1.0, 25.5)
    x[:, 1] = -x[:, 0]
    p = run(["--plant", str(FOUR_POSTER)], drive_axes(x))
    assert p.returncode == 2 and p.stdout == ""
    assert "a warp of 51 mm between the axes is beyond the limit +-50 mm" in p.stderr
