"""A stand-in for the linear virtual rig, for host tests only.

A discrete model of the soft PID-FF servo-hydraulic position loop of the
firmware's linear rig (hil/plants/linear.ini, the default before issue 13),
at `rate_hz`:

- controller ``u = kp (r - x) + kff * (dr/dt) / v_max`` (P plus velocity
  feed-forward, dr/dt as a backward difference), clamped to +-1;
- servo-valve ``spool/u = wn^2 / (s^2 + 2 zeta wn s + wn^2)``, exact ZOH;
- actuator ``dx/dt = v_max * spool`` (forward step of the integrator), with a
  flow asymmetry: retraction (spool < 0) runs at ``1 - asymmetry`` of the
  extension speed;
- optional extras for a mismatched "plant B": an output resonance
  ``wr^2 / (s^2 + 2 zeta_r wr s + wr^2)`` (ZOH), a pure delay of
  `delay_ticks`, and white sensor noise.

Defaults (kp = 0.0028 /mm, kff = 0.47, valve 97 Hz / 0.3, v_max = 4500 mm/s)
give uncorrected fits of about 47 / 74 / 91 % on the reference set (the
real virtual rig, build/rigsim, gives 34 / 75 / 94 %). ki is an optional
integral gain (0 by default).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import signal as sps


def _zoh_2nd_order(f_hz: float, zeta: float, rate_hz: float):
    wn = 2 * np.pi * f_hz
    a = np.array([[0.0, 1.0], [-wn * wn, -2 * zeta * wn]])
    b = np.array([[0.0], [wn * wn]])
    c = np.array([[1.0, 0.0]])
    ad, bd, cd, _, _ = sps.cont2discrete((a, b, c, np.zeros((1, 1))), 1.0 / rate_hz,
                                         method="zoh")
    return ad, bd.ravel(), cd.ravel()


@dataclass
class StandInRig:
    """Callable drive (mm) -> response (mm) at `rate_hz`; see module doc."""

    rate_hz: float = 1000.0
    kp_per_mm: float = 0.0028
    ki_per_mm_s: float = 0.0
    kff: float = 0.47
    valve_hz: float = 97.0
    valve_zeta: float = 0.3
    v_max_mm_s: float = 4500.0
    asymmetry: float = 0.0
    resonance_hz: float | None = None
    resonance_zeta: float = 0.05
    delay_ticks: int = 0
    noise_mm_rms: float = 0.0
    seed: int = 0

    def __call__(self, drive: np.ndarray) -> np.ndarray:
        r = np.asarray(drive, dtype=float)
        ad, bd, cd = _zoh_2nd_order(self.valve_hz, self.valve_zeta, self.rate_hz)
        a11, a12, a21, a22 = ad[0, 0], ad[0, 1], ad[1, 0], ad[1, 1]
        b1, b2 = bd
        dt = 1.0 / self.rate_hz
        kp, kff_v = self.kp_per_mm, self.kff / self.v_max_mm_s * self.rate_hz
        vdt = self.v_max_mm_s * dt
        vneg = vdt * (1.0 - self.asymmetry)
        s1 = s2 = x = r_prev = ei = 0.0
        ki_dt = self.ki_per_mm_s * dt
        out = np.empty(r.size)
        for k, rk in enumerate(r.tolist()):
            ei += ki_dt * (rk - x)
            u = kp * (rk - x) + ei + kff_v * (rk - r_prev)
            u = 1.0 if u > 1.0 else (-1.0 if u < -1.0 else u)
            r_prev = rk
            s_old = s1  # spool = first valve state
            s1, s2 = a11 * s1 + a12 * s2 + b1 * u, a21 * s1 + a22 * s2 + b2 * u
            spool = 0.5 * (s_old + s1)  # trapezoidal integration of the flow
            x += (vdt if spool >= 0.0 else vneg) * spool
            out[k] = x
        y = out
        if self.resonance_hz is not None:
            rd, rb, rc = _zoh_2nd_order(self.resonance_hz, self.resonance_zeta, self.rate_hz)
            ss = sps.dlti(rd, rb[:, None], rc[None, :], np.zeros((1, 1)), dt=dt)
            num, den = sps.ss2tf(ss.A, ss.B, ss.C, ss.D)
            y = sps.lfilter(num.ravel(), den, y)
        if self.delay_ticks:
            y = np.concatenate([np.zeros(self.delay_ticks), y[:-self.delay_ticks]])
        if self.noise_mm_rms:
            rng = np.random.default_rng(self.seed)
            y = y + self.noise_mm_rms * rng.standard_normal(y.size)
        return y


def plant_a(**kw) -> StandInRig:
    """The nominal stand-in rig (plant A)."""
    return StandInRig(**kw)


def plant_b(**kw) -> StandInRig:
    """Plant A plus a 200 Hz, zeta 0.05 output resonance, one tick of delay
    and a 7 % flow asymmetry between extension and retraction."""
    kw.setdefault("resonance_hz", 200.0)
    kw.setdefault("delay_ticks", 1)
    kw.setdefault("asymmetry", 0.07)
    return StandInRig(**kw)
