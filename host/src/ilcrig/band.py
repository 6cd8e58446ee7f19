"""The trusted band of a model: where the data say it may correct a drive.

A model identified from a rig is only as good as the data it came from. Below
the lowest and above the highest frequency the identification excited, an ARX
model extrapolates; where the response is not coherent with the drive (noise,
nonlinear distortion) or where the model and the measured frequency response
disagree, it is not the rig. A correction applied there can make a rig worse,
so ilcrig corrects a drive only inside a band with two edges, found from the
identification data (:func:`trusted_band`), and leaves it exactly as it was
outside (:meth:`Band.weight`); below the lower edge the plant estimate may
instead use the position loop's DC asymptote (:mod:`ilcrig.estimate`).

A frequency f counts as trusted when all three hold (thresholds are the
module's constants):

1. **excited**: the Welch PSD of the identification input at f is within
   :data:`EXCITATION_DB` (40 dB) of its peak;
2. **coherent**: the coherence of the H1 estimate (:func:`ilcrig.frf.h1`) is
   at least :data:`COHERENCE_MIN` (0.9). With the 8 segments of the FRF that
   leaves H1 a relative standard deviation of at most 8 %, which the
   agreement test allows for; at 0.95, a band ended at a one-bin dip (0.93 at
   81 Hz, on a rig whose coherence is 0.93-0.99 up to 100 Hz) and left the
   error of a 0.5-100 Hz reference above it uncorrected;
3. **agreed**: the model's response differs from H1 by at most
   :data:`AGREEMENT_MAX` (10 %) of |H1|, plus twice H1's own standard
   deviation, ``|H1| sqrt((1 - coh) / (2 n_seg coh))`` (Bendat and Piersol).

**Down to DC.** A position loop tracks a constant: its static gain is 1. When
the model's static gain is within :data:`STATIC_GAIN_TOL` (2 %) of 1 and no
excited frequency below the band failed the coherence or agreement test (the
band ends there only for want of excitation or FRF resolution), the model's
low-frequency asymptote is that of a position loop, and the band reaches
down to DC. That is what lets a correction take out the slow
drift of an asymmetric (single-rod) actuator. A model that disagrees with the
FRF at the low edge (the failure this band exists for) never gets it.

The band is the longest run of trusted frequencies (gaps of at most
:data:`GAP_BINS` FRF bins bridged), and each edge says why it ends there: the
first test that fails just outside it, or the FRF's own range. The FRF uses
the longest power-of-two segments that give 8 half-overlapping Hann segments
(4096 samples, 0.24 Hz bins, for 20 s at 1 kHz); its first bin above DC is
never trusted (Hann leakage from DC and from the second bin dominates it), so
the lowest trusted frequency is twice the bin spacing.

The weight is 1 inside ``[lo_hz, hi_hz]`` and falls to 0 over a raised-cosine
transition just outside each edge, :data:`EDGE_RATIO` wide (10 %): the drive
is left exactly as it was below ``lo_hz / EDGE_RATIO`` and above
``hi_hz * EDGE_RATIO``.

Arrays: 1-D records of shape ``(n,)`` at ``rate_hz`` (mm for drives and
responses); frequencies in Hz.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy import signal as sps

from ilcrig import _checks, frf
from ilcrig.errors import InputError, InputTypeError

__all__ = [
    "AGREEMENT_MAX",
    "COHERENCE_MIN",
    "EDGE_RATIO",
    "EXCITATION_DB",
    "GAP_BINS",
    "STATIC_GAIN_TOL",
    "Band",
    "identification_frf",
    "trusted_band",
]

#: Input PSD at least this far (dB) below its peak counts as not excited.
EXCITATION_DB = -40.0
#: Smallest coherence of a trusted frequency.
COHERENCE_MIN = 0.9
#: Largest relative difference of model and FRF at a trusted frequency.
AGREEMENT_MAX = 0.10
#: Runs of at most this many failing FRF bins inside the band are bridged.
GAP_BINS = 2
#: Width of each edge's raised-cosine transition, as a frequency ratio.
EDGE_RATIO = 1.1
#: A model whose static gain is within this of 1 is a position loop at DC.
STATIC_GAIN_TOL = 0.02


class _Model(Protocol):
    rate_hz: float

    def frequency_response(self, f_hz: ArrayLike) -> NDArray[np.complex128]: ...


@dataclass(frozen=True)
class Band:
    """A trusted band with two edges.

    Attributes
    ----------
    lo_hz, hi_hz : float
        The edges, Hz; ``0 <= lo_hz < hi_hz``.
    lo_reason, hi_reason : str
        Why each edge lies where it does (printed by ``ilcrig identify``).
    """

    lo_hz: float
    hi_hz: float
    lo_reason: str = ""
    hi_reason: str = ""

    def __post_init__(self) -> None:
        lo = _checks.real(self.lo_hz, "lo_hz")
        hi = _checks.real(self.hi_hz, "hi_hz")
        if not (np.isfinite(lo) and np.isfinite(hi) and 0.0 <= lo < hi):
            raise InputError(f"a band needs 0 <= lo_hz < hi_hz, got ({self.lo_hz}, {self.hi_hz})")

    def weight(self, f_hz: ArrayLike) -> NDArray[np.float64]:
        """The correction weight: 1 inside the band, 0 outside the transitions.

        Parameters
        ----------
        f_hz : array_like, shape (m,)
            Frequencies, Hz (the sign is ignored).

        Returns
        -------
        ndarray, shape (m,)
            In [0, 1]: raised-cosine from 0 at ``lo_hz / EDGE_RATIO`` to 1 at
            ``lo_hz``, 1 up to ``hi_hz``, down to 0 at ``hi_hz * EDGE_RATIO``.
        """
        f = np.abs(np.atleast_1d(np.asarray(f_hz, dtype=np.float64)))
        w = np.zeros_like(f)
        lo, hi = self.lo_hz, self.hi_hz
        w[(f >= lo) & (f <= hi)] = 1.0
        if lo > 0:
            a = lo / EDGE_RATIO
            rise = (f > a) & (f < lo)
            w[rise] = 0.5 - 0.5 * np.cos(np.pi * (f[rise] - a) / (lo - a))
        else:
            w[f < hi] = 1.0
        b = hi * EDGE_RATIO
        fall = (f > hi) & (f < b)
        w[fall] = 0.5 + 0.5 * np.cos(np.pi * (f[fall] - hi) / (b - hi))
        return w

    def describe(self) -> str:
        """One line: the band and why each edge lies there."""
        return (
            f"trusted band {self.lo_hz:.3g}-{self.hi_hz:.4g} Hz (lower edge: {self.lo_reason}; "
            f"upper edge: {self.hi_reason})"
        )

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form (``trusted_hz`` and the reasons of model.json)."""
        return {
            "trusted_hz": [self.lo_hz, self.hi_hz],
            "trusted_reason": {"lo": self.lo_reason, "hi": self.hi_reason},
        }


def _segment_length(n: int) -> int:
    """The largest power of two giving at least 8 half-overlapping Welch segments."""
    p = 16
    while 1 + (n - 2 * p) // p >= 8:
        p *= 2
    return p


def identification_frf(u: ArrayLike, y: ArrayLike, rate_hz: float) -> frf.FrfEstimate:
    """The H1 estimate the trusted band is judged on (see module doc for its segments).

    Parameters
    ----------
    u, y : array_like, shape (n,)
        The identification input and output, mm; n >= 256.
    rate_hz : float
        Sample rate, Hz.

    Returns
    -------
    ilcrig.frf.FrfEstimate
    """
    ua = _checks.signal(u, "u", min_len=256)
    ya = _checks.signal(y, "y", min_len=256)
    _checks.same_length(ua, ya, "u and y")
    return frf.h1(ua, ya, _checks.positive(rate_hz, "rate_hz"), nperseg=_segment_length(ua.size))


def trusted_band(u: ArrayLike, y: ArrayLike, model: _Model, rate_hz: float) -> Band:
    """The band where the identification data support `model` (see module doc).

    Parameters
    ----------
    u, y : array_like, shape (n,)
        The identification input (drive) and output (response), mm.
    model : object with ``frequency_response(f_hz)`` and ``rate_hz``
        The model identified from them (e.g. :class:`ilcrig.arx.ArxModel`).
    rate_hz : float
        Sample rate, Hz.

    Returns
    -------
    Band

    Raises
    ------
    InputError
        On bad records, or when no frequency passes all three tests.
    """
    if not callable(getattr(model, "frequency_response", None)):
        raise InputTypeError(
            f"model must have frequency_response(f_hz), got {type(model).__name__}"
        )
    ua = _checks.signal(u, "u", min_len=256)
    rate = _checks.positive(rate_hz, "rate_hz")
    nperseg = _segment_length(ua.size)
    est = identification_frf(ua, y, rate)
    n_seg = 1 + (ua.size - nperseg) // (nperseg // 2)
    f = est.f_hz
    h = est.siso()
    coh = est.coherence[:, 0]
    _, puu_all = sps.welch(ua, fs=rate, nperseg=nperseg, noverlap=nperseg // 2)
    puu = np.asarray(puu_all[1 : f.size + 1], dtype=np.float64)
    excited = puu >= puu.max() * 10 ** (EXCITATION_DB / 10)
    with np.errstate(divide="ignore", invalid="ignore"):
        sd = np.abs(h) * np.sqrt(np.clip(1 - coh, 0, None) / (2 * n_seg * coh))
        diff = np.abs(model.frequency_response(f) - h)
        agreed = diff <= AGREEMENT_MAX * np.abs(h) + 2 * sd
    coherent = coh >= COHERENCE_MIN
    ok = excited & coherent & agreed & np.isfinite(h)
    ok[0] = False  # the first bin is leakage from DC and the second under a Hann window
    if not np.any(ok):
        raise InputError(
            "no frequency of the identification passes the trust tests (excited, coherence "
            f">= {COHERENCE_MIN}, model within {AGREEMENT_MAX:.0%} of the FRF): the model "
            "cannot correct a drive"
        )
    # bridge short gaps, then take the longest run
    good = ok.copy()
    bad_runs = _runs(~ok)
    for a, b in bad_runs:
        if a > 0 and b < ok.size and b - a <= GAP_BINS:
            good[a:b] = True
    runs = _runs(good)
    a, b = max(runs, key=lambda r: r[1] - r[0])

    def why(i: int, edge: str) -> str:
        if i <= 0:
            return f"the lowest frequency the {nperseg}-sample FRF resolves"
        if i >= ok.size:
            return "the highest frequency the FRF resolves"
        fi = f"{f[i]:.3g} Hz"
        if not excited[i]:
            return f"the identification input is more than {-EXCITATION_DB:.0f} dB down at {fi}"
        if not coherent[i]:
            return f"coherence {coh[i]:.2f} < {COHERENCE_MIN} at {fi}"
        return f"model and FRF differ by {diff[i] / abs(h[i]):.0%} at {fi}"

    lo, lo_reason = float(f[a]), why(a - 1, "lo")
    # A position loop tracks at DC: a model whose static gain is 1 and whose
    # response reaches the measured one at the lower edge is trusted below it.
    # So the slow drift an asymmetric actuator produces is corrected too.
    dc = complex(model.frequency_response(np.array([0.0]))[0])
    below = slice(1, a)  # bins under the band (the first is never tested)
    contradicted = bool(np.any((excited & ~(coherent & agreed))[below]))
    if abs(dc - 1.0) <= STATIC_GAIN_TOL and not contradicted:
        lo_reason = (
            f"none: the model's static gain is {abs(dc):.3f} (a position loop tracks at DC) "
            f"and nothing measured below {f[a]:.3g} Hz contradicts it, so the band reaches "
            "down to DC"
        )
        lo = 0.0
    return Band(lo, float(f[b - 1]), lo_reason, why(b, "hi"))


def _runs(mask: NDArray[np.bool_]) -> list[tuple[int, int]]:
    """Half-open index ranges [a, b) where `mask` is True."""
    m = np.concatenate([[False], mask, [False]]).astype(np.int8)
    d = np.diff(m)
    return list(zip(np.flatnonzero(d == 1).tolist(), np.flatnonzero(d == -1).tolist(), strict=True))
