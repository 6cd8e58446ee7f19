"""A seeded family of mismatched virtual rigs, as plant files for build/rigsim.

Robust correction is judged on rigs the project's defaults were never tuned
on. :func:`draw` makes ``n`` plant files, each parameter drawn uniformly
(log-uniformly for frequencies and gains) over:

- position-loop gain ``controller.kp``: 0.5-10 x the default rig's;
- servo-valve: 60-200 Hz, damping 0.2-0.7;
- oil column: 40-300 Hz, damping 0.05-0.2, or off (rigid), one in three off;
- a passenger-car damper specimen, or none (one in two);
- LVDT noise 1-10 um rms;

and redraws any rig whose linearised position loop has less than 6 dB gain
margin or 45 degrees phase margin (no real rig is tuned that way).

One rig in three is hydraulic (slots 1, 5, 7, 11, ... : ``i % 6`` in {1, 5},
so half of them drift): rigsim's chamber model (docs/plant-physics.md), sized
around hil/plants/mts850.ini, an 850-class rig. Its controller, valve
dynamics, specimen and noise are drawn over the ranges above; the oil column
follows from the chambers instead of being drawn, and:

- a PI position loop: ``controller.ki`` = kp x 2 pi x (0.5-2 Hz), since
  P-only control leaves a single-rod actuator or a leaking piston a standing
  position error (0.8 mm on a first draw) that no real rig is left with;
- rated flow 40-100 L/min at 70 bar (Moog G761 / D633 sizes), 207 bar supply,
  3 bar return;
- piston area A1 4-8 cm^2 (mts850: 4.52); one in three double-rod (45 mm
  bore, the rod for that annulus), else single-rod with the area ratio
  A2/A1 uniform 0.5-0.9 (the flow asymmetry: A1 the full bore);
- moving mass 8-25 kg, hose volume 15-60 cm^3 a chamber, effective bulk
  modulus 1100-1600 MPa, piston leakage 0-0.005 L/(min bar);
- seal friction: Coulomb 20-200 N, break-away 1.1-2 x Coulomb, Stribeck
  velocity 5-20 mm/s, viscous 50-500 N s/m (mts850: 50 N, 80 N, 10 mm/s,
  100 N s/m).

Drawing the hydraulic slots from a stream of their own keeps every linear
slot the rig it was before hydraulic rigs were added (``draw(4)[3]``, the
HIL case, included). The standard references can be beyond such a rig (at
the set's earlier amplitudes pink at 5 mm rms needed ~3.6 m/s), so :func:`scaled_references` scales each
reference for a hydraulic rig to what it can track: the factor ``rigsim
--capacity`` reports for the reference taken as the motion (oil force within
1/1.3 of stall, i.e. the peak load pressure within 0.77 of supply minus
return, and the spool within full command), rounded down to two digits,
never above 1.

One rig in three drifts (``i % 3 == 2``): before each rig play after the
first, the valve flow gain takes a step of +-2 % (``actuator.max_velocity_mm_s``,
on a hydraulic rig ``valve.rated_flow_l_min``) and the oil-column frequency
one of +-0.5 % (on a hydraulic rig the bulk modulus by the square of that
step), random signs, seeded: :meth:`Rig.plant_text` of play k gives that
play's plant file.

The linearised loop for the margins (continuous, with the sampled loop's
1.5-tick delay, ZOH plus the controller's one-tick measurement delay)::

    L(s) = kp * wv^2/(s^2 + 2 zv wv s + wv^2) * vmax / (s (1 + tau s))
           * (2 zo wo s + wo^2)/(s^2 + 2 zo wo s + wo^2) * exp(-1.5 s / rate)

(the oil-column factor is the mass position over the piston position, as
firmware/core/rig_actuator.h models it). On a hydraulic rig, linearised at
null spool and no load, the velocity per full command is the no-load
velocity and the oil column a spring-mass of its own::

    L(s) = (kp + ki/s) * wv^2/(s^2 + 2 zv wv s + wv^2) * v0 / s
           * wo^2/(s^2 + 2 zo wo s + wo^2) * exp(-1.5 s / rate)

with v0 and wo (mid-stroke) as ``rigsim --capacity`` reports them, and zo
Merritt's hydraulic damping without the valve's flow-pressure coefficient
(conservative: a critically centred valve has none at null): leakage
Cl wo M / (2 A1^2) plus the viscous friction and the specimen's compression
damping, b / (2 M wo).
"""

from __future__ import annotations

import io
import math
import re
import subprocess
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
RIGSIM = ROOT / "build" / "rigsim"

#: The linear rig's values the family scales (hil/plants/linear.ini, the default rig before issue 13).
DEFAULT_KP = 0.0028
VMAX_MM_S = 4500.0
TAU_S = 0.3e-3
RATE_HZ = 1000.0


def _logu(rng: np.random.Generator, lo: float, hi: float) -> float:
    return float(np.exp(rng.uniform(np.log(lo), np.log(hi))))


def margins(kp: float, valve_hz: float, valve_zeta: float, oil_hz: float, oil_zeta: float,
            vmax: float = VMAX_MM_S, rate_hz: float = RATE_HZ,
            hydraulic: bool = False, ki: float = 0.0) -> tuple[float, float]:
    """Gain margin (dB) and phase margin (degrees) of the linearised loop
    (`hydraulic`: the chamber model's form, see the module documentation)."""
    f = np.logspace(-2, np.log10(rate_hz / 2), 20000)
    s = 2j * np.pi * f
    wv = 2 * np.pi * valve_hz
    loop = (kp + ki / s) * wv**2 / (s**2 + 2 * valve_zeta * wv * s + wv**2) * vmax / s
    wo = 2 * np.pi * oil_hz
    if hydraulic:
        loop *= wo**2 / (s**2 + 2 * oil_zeta * wo * s + wo**2)
    else:
        loop /= 1 + TAU_S * s
    if oil_hz > 0 and not hydraulic:
        loop *= (2 * oil_zeta * wo * s + wo**2) / (s**2 + 2 * oil_zeta * wo * s + wo**2)
    loop *= np.exp(-1.5 * s / rate_hz)
    mag, ph = np.abs(loop), np.unwrap(np.angle(loop))
    cross = np.flatnonzero((mag[:-1] >= 1) & (mag[1:] < 1))
    pm = 180.0 + np.degrees(ph[cross[0]]) if cross.size else 180.0
    # gain margin: the smallest 1/|L| where the phase passes -180 (mod 360)
    wraps = np.flatnonzero(np.diff(np.floor((ph + np.pi) / (2 * np.pi))) != 0)
    gm = min((-20 * np.log10(mag[i]) for i in wraps), default=np.inf)
    return float(gm), float(pm)


def capacity(plant_text: str, drive: np.ndarray, tmp: Path,
             rate_hz: float = RATE_HZ) -> dict[str, float]:
    """``rigsim --capacity`` of `drive` (mm) on a plant file: the no-load velocity
    (mm/s), the mid-stroke oil column (Hz), the peak load pressure played through
    the loop and the peak oil force demanded (fractions of supply minus return and
    of stall), the peak spool played (fraction of its limit), and the factor the
    drive is trackable up to."""
    plant = tmp / "capacity.ini"
    plant.write_text(plant_text)
    t = np.arange(drive.size) / rate_hz
    csv = "time_s,drive_mm\n" + "\n".join(f"{a:.6f},{b:.9g}" for a, b in zip(t, drive))
    p = subprocess.run([str(RIGSIM), "--plant", str(plant), "--capacity"], input=csv,
                       capture_output=True, text=True, timeout=120, check=False)
    if p.returncode != 0:
        raise RuntimeError(f"rigsim --capacity failed on {plant}: {p.stderr.strip()}")

    def num(pattern: str) -> float:
        m = re.search(pattern, p.stdout)
        if m is None:
            raise RuntimeError(f"rigsim --capacity: no {pattern!r} in its output")
        return float(m.group(1))

    return {"v_no_load_mm_s": num(r"no-load velocity ([0-9.]+) mm/s"),
            "oil_mid_hz": num(r"oil column ([0-9.]+) Hz at mid-stroke"),
            "played_pressure": num(r"peak load pressure / \(supply - return\)\s+([0-9.]+)"),
            "played_spool": num(r"peak spool / spool limit\s+([0-9.]+)"),
            "demanded_force": num(r"peak oil force / stall force\s+([0-9.]+)"),
            "trackable": num(r"trackable up to this x drive\s+([0-9.]+)")}


@dataclass
class Rig:
    """One rig of the family: its keys, and how it drifts from play to play."""

    name: str
    keys: dict[str, float]
    drifts: bool
    seed: int
    gm_db: float
    pm_deg: float
    hydraulic: bool = False
    oil_hz: float = 0.0  # a hydraulic rig's mid-stroke oil column (rigsim --capacity)
    _steps: list[tuple[float, float]] = field(default_factory=list, repr=False)

    def plant_text(self, play: int = 0) -> str:
        """The plant file of rig play `play` (0: the rig as drawn)."""
        keys = dict(self.keys)
        if self.drifts and play > 0:
            rng = np.random.default_rng(self.seed + 7919)
            gain, oil = 1.0, 1.0
            for _ in range(play):
                gain *= 1 + 0.02 * rng.choice((-1.0, 1.0))
                oil *= 1 + 0.005 * rng.choice((-1.0, 1.0))
            flow = "valve.rated_flow_l_min" if self.hydraulic else "actuator.max_velocity_mm_s"
            keys[flow] = keys[flow] * gain
            # kff is a fraction of the ideal 1/v_max (on a hydraulic rig of the
            # orifice law's no-load velocity, proportional to the rated flow):
            # keep the controller's absolute feed-forward as it was (the valve
            # drifted, not the tuning)
            keys["controller.kff"] = keys["controller.kff"] * gain
            if self.hydraulic:  # the oil column goes as the square root of the bulk modulus
                keys["hydraulics.bulk_modulus_mpa"] *= oil**2
            elif keys.get("oil_column.frequency_hz", 0.0) > 0:
                keys["oil_column.frequency_hz"] *= oil
        return "".join(f"{k} = {v:.9g}\n" for k, v in keys.items())

    def describe(self) -> str:
        k = self.keys
        if self.hydraulic:
            a1 = k["actuator.area_ratio"] < 1
            bore, rod = k["actuator.bore_mm"], k["actuator.rod_mm"]
            oil = (f"hydraulic {k['valve.rated_flow_l_min']:.0f} L/min, "
                   f"{'single' if a1 else 'double'}-rod {bore:.1f}/{rod:.1f} mm "
                   f"(A2/A1 {k['actuator.area_ratio']:.2f}), {k['actuator.moving_mass_kg']:.0f} kg, "
                   f"oil {self.oil_hz:.0f} Hz, friction {k['friction.coulomb_n']:.0f}/"
                   f"{k['friction.breakaway_n']:.0f} N")
        else:
            oil = (f"oil {k['oil_column.frequency_hz']:.0f} Hz/{k['oil_column.damping']:.2f}"
                   if k.get("oil_column.frequency_hz", 0) else "rigid")
        spec = "damper" if k.get("specimen.rebound_n_s_m", 0) else "no specimen"
        return (f"kp x{k['controller.kp'] / DEFAULT_KP:.2f}, valve "
                f"{k['valve.natural_frequency_hz']:.0f} Hz/{k['valve.damping']:.2f}, {oil}, "
                f"{spec}, noise {k['sensor.noise_um_rms']:.1f} um"
                f"{', drifts' if self.drifts else ''} (GM {self.gm_db:.1f} dB, "
                f"PM {self.pm_deg:.0f} deg)")


DAMPER = {"specimen.compression_n_s_m": 1500.0, "specimen.rebound_n_s_m": 4000.0,
          "specimen.blowoff_mm_s": 300.0, "specimen.blowoff_ratio": 0.3}


def _hydraulic(rng: np.random.Generator, i: int, seed: int, tmp: Path) -> Rig:
    """One hydraulic rig of slot `i` (see the module documentation), redrawn until
    its linearised loop has the margins."""
    while True:
        kp = DEFAULT_KP * _logu(rng, 0.5, 10.0)
        vhz, vz = _logu(rng, 60.0, 200.0), float(rng.uniform(0.2, 0.7))
        damper = rng.uniform() < 0.5
        noise = float(rng.uniform(1.0, 10.0))
        # integral action, corner 0.5-2 Hz: a P-only loop leaves a single-rod
        # actuator (and any piston leakage) a standing position error, and no
        # hydraulic rig's controller is tuned that way
        ki = min(0.4, kp * 2 * np.pi * _logu(rng, 0.5, 2.0))
        a1_mm2 = 100.0 * _logu(rng, 4.0, 8.0)
        if rng.uniform() < 1 / 3:
            ratio, bore = 1.0, 45.0
            rod = round(math.sqrt(bore**2 - 4 * a1_mm2 / math.pi), 2)
        else:
            ratio = float(rng.uniform(0.5, 0.9))
            bore = round(math.sqrt(4 * a1_mm2 / math.pi), 2)
            rod = round(bore * math.sqrt(1 - ratio), 2)
            # the ratio of the rounded sizes, rounded up: chamber 1 never above the bore
            ratio = math.ceil((1 - (rod / bore) ** 2) * 1e8) / 1e8
        mass = _logu(rng, 8.0, 25.0)
        leak = float(rng.uniform(0.0, 0.005))
        coulomb = _logu(rng, 20.0, 200.0)
        viscous = _logu(rng, 50.0, 500.0)
        keys: dict[str, float] = {
            "controller.kp": kp,
            "controller.ki": ki,
            "controller.kff": 0.57,
            "valve.natural_frequency_hz": vhz,
            "valve.damping": vz,
            "valve.rated_flow_l_min": _logu(rng, 40.0, 100.0),
            "valve.rated_drop_bar": 70.0,
            "hydraulics.supply_bar": 207.0,
            "hydraulics.return_bar": 3.0,
            "hydraulics.bulk_modulus_mpa": float(rng.uniform(1100.0, 1600.0)),
            "actuator.bore_mm": bore,
            "actuator.rod_mm": rod,
            "actuator.area_ratio": ratio,
            "actuator.max_velocity_mm_s": 0.0,
            "actuator.moving_mass_kg": mass,
            "actuator.hose_volume_cm3": _logu(rng, 15.0, 60.0),
            "actuator.leakage_l_min_bar": leak,
            "friction.coulomb_n": coulomb,
            "friction.breakaway_n": coulomb * float(rng.uniform(1.1, 2.0)),
            "friction.stribeck_mm_s": float(rng.uniform(5.0, 20.0)),
            "friction.viscous_n_s_m": viscous,
            "friction.smoothing_mm_s": 2.0,
            "sensor.noise_um_rms": noise,
            "sensor.seed": float(seed + i),
        }
        if damper:
            keys.update(DAMPER)
        cap = capacity("".join(f"{k} = {v:.9g}\n" for k, v in keys.items()), np.zeros(3), tmp)
        wo = 2 * np.pi * cap["oil_mid_hz"]
        a1_m2 = a1_mm2 * 1e-6
        cl = leak / 60e3 / 1e5  # L/(min bar) -> m^3/(s Pa)
        b = viscous + (DAMPER["specimen.compression_n_s_m"] if damper else 0.0)
        zo = cl * wo * mass / (2 * a1_m2**2) + b / (2 * mass * wo)
        gm, pm = margins(kp, vhz, vz, cap["oil_mid_hz"], zo, vmax=cap["v_no_load_mm_s"],
                         hydraulic=True, ki=ki)
        if gm >= 6.0 and pm >= 45.0:
            return Rig(f"rig{i:02d}", keys, drifts=(i % 3 == 2), seed=seed + 1000 * i,
                       gm_db=gm, pm_deg=pm, hydraulic=True, oil_hz=cap["oil_mid_hz"])


def is_hydraulic_slot(i: int) -> bool:
    """Slots 1, 5, 7, 11, 13, ...: a third of the rigs, half of them drifting."""
    return i % 6 in (1, 5)


def draw(n: int, seed: int = 2026) -> list[Rig]:
    """`n` rigs, seeded; see the module documentation."""
    import tempfile

    rng = np.random.default_rng(seed)
    rigs: list[Rig] = []
    with tempfile.TemporaryDirectory(prefix="rigfamily-") as tmp:
        while len(rigs) < n:
            kp = DEFAULT_KP * _logu(rng, 0.5, 10.0)
            vhz, vz = _logu(rng, 60.0, 200.0), float(rng.uniform(0.2, 0.7))
            oil_on = rng.uniform() >= 1 / 3
            ohz, oz = _logu(rng, 40.0, 300.0), float(rng.uniform(0.05, 0.2))
            damper = rng.uniform() < 0.5
            noise = float(rng.uniform(1.0, 10.0))
            gm, pm = margins(kp, vhz, vz, ohz if oil_on else 0.0, oz)
            if gm < 6.0 or pm < 45.0:
                continue
            i = len(rigs)
            if is_hydraulic_slot(i):  # the linear draw is spent: the later slots keep theirs
                rigs.append(_hydraulic(np.random.default_rng([seed, i]), i, seed, Path(tmp)))
                continue
            keys: dict[str, float] = {
                "controller.kp": kp,
                "controller.kff": 0.57,
                "valve.natural_frequency_hz": vhz,
                "valve.damping": vz,
                "actuator.max_velocity_mm_s": VMAX_MM_S,
                "oil_column.frequency_hz": ohz if oil_on else 0.0,
                "oil_column.damping": oz,
                "sensor.noise_um_rms": noise,
                "sensor.seed": float(seed + i),
            }
            if damper:
                keys.update(DAMPER)
            rigs.append(Rig(f"rig{i:02d}", keys, drifts=(i % 3 == 2), seed=seed + 1000 * i,
                            gm_db=gm, pm_deg=pm))
    return rigs


def identification_stimulus(rig: Rig, tmp: Path, rate_hz: float = RATE_HZ,
                            duration_s: float = 20.0) -> np.ndarray:
    """ilcrig's built-in identification multisine (mm), scaled for a hydraulic rig
    as :func:`scaled_references` scales a reference (what ``ilcrig identify``
    with a lower stimulus level would play on such a rig)."""
    from ilcrig import workflow

    u, _ = workflow.identification_stimulus(rate_hz, duration_s)
    return scaled_references(rig, {"id": u}, tmp)[0]["id"]


def scaled_references(rig: Rig, refs: dict[str, np.ndarray],
                      tmp: Path) -> tuple[dict[str, np.ndarray], dict[str, float]]:
    """The references `rig` can track, and the factor each was scaled by: 1 on a
    linear rig; on a hydraulic rig the factor ``rigsim --capacity`` finds for the
    reference as the motion, rounded down to two digits, at most 1."""
    out, scale = {}, {}
    for key, r in refs.items():
        k = 1.0
        if rig.hydraulic:
            k = min(1.0, math.floor(capacity(rig.plant_text(0), r, tmp)["trackable"] * 100) / 100)
        out[key], scale[key] = k * r, k
    return out, scale


def play(drive: np.ndarray, plant_text: str, tmp: Path, rate_hz: float = RATE_HZ) -> np.ndarray:
    """Play `drive` (mm) on a plant file's rig through build/rigsim."""
    plant = tmp / "plant.ini"
    plant.write_text(plant_text)
    t = np.arange(drive.size) / rate_hz
    csv = "time_s,drive_mm\n" + "\n".join(f"{a:.6f},{b:.9g}" for a, b in zip(t, drive))
    p = subprocess.run([str(RIGSIM), "--plant", str(plant)], input=csv, capture_output=True,
                       text=True, timeout=120)
    if p.returncode != 0:
        raise RuntimeError(f"rigsim failed on {plant}: {p.stderr.strip()}")
    data = np.loadtxt(io.StringIO(p.stdout), delimiter=",", skiprows=1)
    return np.asarray(data[:, 1], dtype=np.float64)


def slow_road(rate_hz: float, duration_s: float, seed: int = 5) -> np.ndarray:
    """A road with 8 mm rms, at least 80 % of its energy at 0.2-2 Hz, and a pothole:
    a 10 mm Gaussian dip of 20 ms half-width in the middle."""
    from ilcrig import signals

    n = int(round(rate_hz * duration_s))
    base = signals.pink_noise(rate_hz, duration_s, band_hz=(0.2, 2.0), rms_mm=1.0, seed=seed)
    detail = signals.pink_noise(rate_hz, duration_s, band_hz=(2.0, 30.0), rms_mm=1.0,
                                seed=seed + 1)
    x = base + 0.35 * detail
    x = signals.taper(x, rate_hz, 0.5)
    x *= 8.0 / np.sqrt(np.mean(x**2))
    t = (np.arange(n) - n // 2) / rate_hz
    sigma = 0.020 / np.sqrt(2 * np.log(2))  # half width at half depth: 20 ms
    return np.asarray(x - 10.0 * np.exp(-0.5 * (t / sigma) ** 2), dtype=np.float64)


def references(rate_hz: float, duration_s: float) -> dict[str, np.ndarray]:
    """The standard set, the slow road with a pothole, and a 0.2-100 Hz multisine."""
    from ilcrig import signals

    refs = signals.reference_set(rate_hz=rate_hz, duration_s=duration_s)
    refs["slow road"] = slow_road(rate_hz, duration_s)
    refs["wide multisine"] = signals.multisine(rate_hz, duration_s, band_hz=(0.2, 100.0),
                                               rms_mm=3.0, taper_s=0.5, seed=3)
    return refs
