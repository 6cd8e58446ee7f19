"""Drive limits of a rig: stroke, velocity, acceleration.

:class:`Limits` is shared by the ILC loop (:mod:`ilcrig.ilc`), which checks
every proposed drive before it leaves the library, and by the CLI/session
layers. The defaults are the linear virtual rig's (hil/plants/linear.ini, the
default rig before issue 13): an MTS-850-like actuator with 250 mm total
stroke (+-125 mm) and 4500 mm/s at full spool. They are used where no target
is there to ask (``ilcrig iterate``, whose ``--stroke-mm`` and friends set
them; the API with ``limits=None``); on a target, ilcrig reads the target's
own limits (:func:`ilcrig.workflow.rig_limits`). The default rig
(hil/plants/default.ini, a hydraulic 850-class rig) is tighter on velocity:
its target refuses drive steps above 3905 mm/s, twice its orifice-law
no-load velocity of 1952 mm/s.

What is checked: stroke, velocity and acceleration on the drive itself, the
same rule the target enforces on every drive step (a drive it would refuse is
refused here first, with the sample index); and, when the expected motion is
known (the model's prediction, which :mod:`ilcrig.ilc` passes), the stroke on
that motion too. The drive is the command to the PID-FF loop, and a corrected
drive legitimately moves faster than the actuator ever will: it
pre-compensates the valve's roll-off (on the linear rig the corrected 5 mm
rms pink-noise drive peaks at about 5500 mm/s while the motion it produces
peaks at 3700 mm/s). So the velocity limit on drives is, like the target's
default ``limits.velocity_mm_s = 0``, twice the actuator's 4500 mm/s
full-spool velocity: 9000 mm/s.

The acceleration limit is ilcrig's choice: 1.0e7 mm/s^2 (about 1000 g),
the same start value as the target's ``limits.acceleration_mm_s2`` in
hil/plants/linear.ini (and the built-in default, which default.ini takes).
The standard references peaked at 1.6e6 mm/s^2 at their earlier 3 / 5 / 8 mm
rms (less now), and an actuator at full flow reversing at the valve bandwidth
reaches about v_max * 2 pi * f_valve = 2.7e6 mm/s^2, so the limit passes every sane drive
and catches motion no rig of this class can produce (a runaway).

Derivatives are backward differences: velocity ``(u[i] - u[i-1]) * rate_hz``
and acceleration ``(u[i] - 2 u[i-1] + u[i-2]) * rate_hz^2``; the sample
index reported is ``i``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from ilcrig import _checks
from ilcrig.errors import LimitError

__all__ = ["DEFAULT_LIMITS", "Limits"]


@dataclass(frozen=True)
class Limits:
    """Stroke, velocity and acceleration limits of a drive.

    Attributes
    ----------
    stroke_mm : float
        Total stroke, mm; the drive must stay within ``+-stroke_mm / 2``.
    velocity_mm_s : float
        Largest absolute drive velocity (step times rate), mm/s.
    acceleration_mm_s2 : float
        Largest absolute drive acceleration, mm/s^2.
    """

    stroke_mm: float = 250.0
    velocity_mm_s: float = 9000.0
    acceleration_mm_s2: float = 1.0e7

    def __post_init__(self) -> None:
        _checks.positive(self.stroke_mm, "stroke_mm")
        _checks.positive(self.velocity_mm_s, "velocity_mm_s")
        _checks.positive(self.acceleration_mm_s2, "acceleration_mm_s2")

    def check(self, drive: ArrayLike, rate_hz: float, *, motion: ArrayLike | None = None) -> None:
        """Raise LimitError at the first sample violating a limit.

        Stroke is checked first, then velocity, then acceleration; within a
        kind, the earliest sample is reported.

        Parameters
        ----------
        drive : array_like, shape (n,)
            Drive, mm.
        rate_hz : float
            Sample rate, Hz.
        motion : array_like, shape (n,), optional
            Expected motion for this drive (e.g. the model's response), mm;
            it must stay within the stroke too.

        Raises
        ------
        LimitError
            Naming the limit ("stroke", "velocity", "acceleration"), the
            sample index, the value and the bound.
        InputError
            If `drive` is not a finite 1-D array.
        """
        u = _checks.signal(drive, "drive")
        rate = _checks.positive(rate_hz, "rate_hz")
        half = self.stroke_mm / 2.0
        checks = [
            ("stroke", u, half, "mm", 0),
            ("velocity", np.diff(u) * rate, self.velocity_mm_s, "mm/s", 1),
            ("acceleration", np.diff(u, 2) * rate * rate, self.acceleration_mm_s2, "mm/s^2", 2),
        ]
        if motion is not None:
            m = _checks.signal(motion, "motion")
            _checks.same_length(u, m, "drive and motion")
            checks.append(("stroke (expected motion)", m, half, "mm", 0))
        for name, v, bound, unit, offset in checks:
            bad = np.flatnonzero(np.abs(v) > bound)
            if bad.size:
                i = int(bad[0])
                raise LimitError(name, i + offset, float(v[i]), bound, unit)


#: The default rig's limits (used when ``limits=None``).
DEFAULT_LIMITS = Limits()
