"""The plant estimate that iterative learning control inverts, learning from every play.

It starts as the identified ARX model, trusted only inside its band
(:attr:`ilcrig.arx.ArxModel.trusted_hz`, see :mod:`ilcrig.band`). After each
play of a drive ``u`` with response ``y`` (both shape ``(n,)``, mm) on the rig,
:meth:`PlantEstimate.add_play` refines it per frequency:

- **The measured FRF of the plays.** From the DFTs of every play recorded so
  far, weighted by a forgetting factor (:data:`FORGET`, 0.25 per play: the
  latest play counts most, so a drifting rig is followed), smoothed over a
  relative bandwidth of +-:data:`SMOOTH_REL` (4 %, at least +-2 bins), against
  the model's own prediction ``V = P_arx U`` (the ratio of the rig to the
  model is flat where the model is right, so the smoothing adds no bias from
  the response's slope)::

      G(f) = P_arx(f) sum_j a_j Y_j V_j* / sum_j a_j |V_j|^2,
      coh(f) = |sum a Y V*|^2 / (sum a |V|^2 sum a |Y|^2),

  with the relative standard deviation of G, ``sqrt((1 - coh) / (2 m coh))``
  for m smoothed bins (Bendat and Piersol). Only where ``coh >=``
  :data:`COHERENCE_MIN` (and the drive PSD is within :data:`EXCITATION_DB`
  of its peak) does G count: the coherence says whether the plays excited
  the rig there above its noise.
- **Inside the model's band** the estimate is the model times a correction
  ratio ``rho = G / P_arx``, shrunk towards 1 by its own noise,
  ``rho' = 1 + (rho - 1) max(0, 1 - var / |rho - 1|^2)``: a ratio within its
  noise of 1 changes nothing (a linear rig keeps its exact ARX model); a
  significant one (a nonlinear specimen's operating point, a drift) is taken.
- **Outside the model's band**, where the plays excite the rig coherently
  (e.g. a road reference's 0.2-0.5 Hz, below a 0.5 Hz identification, or
  the few tenths of a percent of its energy above 100 Hz that a rig's oil
  column amplifies), G
  itself is the estimate, and the correction weight there is the learned
  weight ``clip((coh - COHERENCE_MIN) / (1 - COHERENCE_MIN) * 2, 0, 1)``.

- **Below the model's band** (when it does not reach DC), where the plays
  do not excite the rig coherently either, the estimate is the position
  loop's low-frequency asymptote: a position loop tracks a constant, so its
  response is 1 at DC, and it meets the model at the band's lower edge
  ``lo``. When the model's static gain ``P_arx(0)`` is within
  :data:`STATIC_GAIN_PULL` (20 %) of 1, the asymptote keeps the model's own
  shape (its lag, identified from the whole record) and pulls its gain to 1
  at DC, ``P(f) = P_arx(f) (1 + (1 / P_arx(0) - 1) (1 - f / lo))``; else it
  is the straight line ``P(f) = 1 + (P_arx(lo) - 1) f / lo``. That is what
  corrects the slow error of a rig whose identification is incoherent at
  low frequency (seal friction and the flow asymmetry of a single-rod
  actuator make a small identification multisine wander there; an
  underlapped valve's null makes its gain depend on the amplitude), where
  the ARX model itself is not trusted. On a rig (``learn=True``) it applies
  by default from the first play on; :func:`ilcrig.workflow.run_correction`
  asks for it from the start (``low_asymptote=True``): its model iterations
  iterate on it (:meth:`PlantEstimate.simulate`) and its rig 0 is predicted
  by it, so the model-corrected drive (``rig 0``) corrects the low band too: on the
  calibrated hydraulic rig (docs/calibration.md) leaving it as it was cost
  rig 0 up to 2.5 points there.

So the estimate a correction inverts is always the best one the data and the
physics of a position loop support; the correction band of a rig play
reaches down to DC.

:meth:`PlantEstimate.predict` gives the response the estimate expects for a
drive: for the first play, the model's simulation; after that, the latest
measured response plus the estimate times the change of the drive, which is
what the estimate claims about the next play.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy import fft as sfft

from ilcrig import _checks
from ilcrig.arx import ArxModel
from ilcrig.band import Band
from ilcrig.errors import InputError, InputTypeError

__all__ = [
    "COHERENCE_MIN",
    "EXCITATION_DB",
    "FORGET",
    "SMOOTH_REL",
    "STATIC_GAIN_PULL",
    "PlantEstimate",
    "model_band",
]

#: Weight of play j's spectra relative to play j + 1's.
FORGET = 0.25
#: Half-width of the frequency smoothing of the plays' FRF, relative.
SMOOTH_REL = 0.04
#: Drive PSD this far (dB) below its peak counts as not excited by the plays:
#: the coherence is the real test (it includes the noise), this only keeps
#: out bins where the drive has next to nothing.
EXCITATION_DB = -80.0
#: Smallest coherence of the plays' FRF that counts.
COHERENCE_MIN = 0.9
#: Below the band, a model whose static gain is within this of 1 keeps its
#: shape, its gain pulled to 1 at DC; else the straight-line asymptote.
STATIC_GAIN_PULL = 0.2


def model_band(model: ArxModel) -> Band:
    """The model's trusted band as a :class:`ilcrig.band.Band`.

    Parameters
    ----------
    model : ArxModel
        With ``trusted_hz``; without one, ``0 .. 0.2 rate_hz`` (a conservative
        guess, said so in the reasons).

    Returns
    -------
    Band
    """
    if not isinstance(model, ArxModel):
        raise InputTypeError(f"model must be an ArxModel, got {type(model).__name__}")
    if model.trusted_hz is not None and model.trusted_hz[1] > model.trusted_hz[0]:
        lo, hi = model.trusted_hz
        reasons = model.trusted_reason or ("", "")
        return Band(max(float(lo), 0.0), float(hi), reasons[0], reasons[1])
    return Band(0.0, 0.2 * model.rate_hz, "no band stored", "no band stored: 0.2 x the rate")


def _moving_sum(
    x: NDArray[np.float64] | NDArray[np.complex128], half: NDArray[np.int64]
) -> NDArray[np.complex128]:
    """``sum x[i - half[i] .. i + half[i]]`` (clipped at the ends), per bin i."""
    c = np.concatenate([[0], np.cumsum(x)])
    i = np.arange(x.size)
    lo = np.clip(i - half, 0, x.size)
    hi = np.clip(i + half + 1, 0, x.size)
    return np.asarray(c[hi] - c[lo], dtype=np.complex128)


@dataclass
class _Learned:
    f_hz: NDArray[np.float64]
    g: NDArray[np.complex128]
    rel_var: NDArray[np.float64]
    weight: NDArray[np.float64]  # 0..1: how much the plays' FRF counts


class PlantEstimate:
    """The ILC's plant estimate: the ARX model in its band, refined from plays.

    Parameters
    ----------
    model : ArxModel
        The identified model (its ``trusted_hz`` is the identification band).
    band : Band, optional
        The identification band; default :func:`model_band`.
    learn : bool, optional
        Refine from plays (:meth:`add_play`); False keeps the model as it is
        (plays on the model itself teach nothing).
    low_asymptote : bool or None, optional
        Below the band's lower edge, the position loop's DC asymptote (see
        module doc). None (default): as `learn`, so on a rig from the first
        play on. True: from the start, before any play (the model iterations
        iterate on :meth:`simulate`, and a rig play of their drive is
        predicted by the same estimate). False: never.
    """

    def __init__(
        self,
        model: ArxModel,
        band: Band | None = None,
        *,
        learn: bool = True,
        low_asymptote: bool | None = None,
    ) -> None:
        if not isinstance(model, ArxModel):
            raise InputTypeError(f"model must be an ArxModel, got {type(model).__name__}")
        if band is not None and not isinstance(band, Band):
            raise InputTypeError(f"band must be a Band or None, got {type(band).__name__}")
        self.model = model
        self.rate_hz = model.rate_hz
        self.band = model_band(model) if band is None else band
        self.learn = learn
        #: Below the band's lower edge, the position loop's DC asymptote (see
        #: module doc): from the first play on by default, from the start
        #: when asked (``low_asymptote=True``).
        asym = learn if low_asymptote is None else bool(low_asymptote)
        self.low_asymptote = asym and self.band.lo_hz > 0
        self._asymptote_from_start = self.low_asymptote and low_asymptote is True
        self._p_lo = self._p_dc = 1.0 + 0j
        if self.low_asymptote:
            with np.errstate(divide="ignore", invalid="ignore"):
                p = model.frequency_response(np.array([self.band.lo_hz, 0.0]))
            self._p_lo, self._p_dc = complex(p[0]), complex(p[1])
        self._plays: list[tuple[NDArray[np.float64], NDArray[np.float64]]] = []
        self._learned: _Learned | None = None

    @property
    def plays(self) -> int:
        """Number of plays learned from."""
        return len(self._plays)

    def add_play(self, drive: ArrayLike, response: ArrayLike) -> None:
        """Learn from one play of `drive` (mm) and its measured `response` (mm).

        Parameters
        ----------
        drive, response : array_like, shape (n,)
            The drive as played (after any level scaling) and the response.
        """
        u = _checks.signal(drive, "drive", min_len=64)
        y = _checks.signal(response, "response", min_len=64)
        _checks.same_length(u, y, "drive and response")
        if self._plays and self._plays[0][0].size != u.size:
            raise InputError(
                f"a play of {u.size} samples after plays of {self._plays[0][0].size}: one "
                "estimate learns from one reference's plays"
            )
        self._plays.append((u.copy(), y.copy()))
        if self.learn:
            self._learned = self._measure()

    def _measure(self) -> _Learned:
        n = self._plays[0][0].size
        f = np.asarray(sfft.rfftfreq(n, 1.0 / self.rate_hz), dtype=np.float64)
        p = self.model.frequency_response(f)
        suu = np.zeros(f.size)
        syy = np.zeros(f.size)
        syu = np.zeros(f.size, dtype=np.complex128)
        a = 1.0
        for u, y in reversed(self._plays):
            # against the model's prediction: the ratio Y / (P U) is flat where the
            # model is right, so smoothing it over neighbouring bins adds no bias
            # from the model's own slope
            uf, yf = p * sfft.rfft(u), sfft.rfft(y)
            suu += a * np.abs(uf) ** 2
            syy += a * np.abs(yf) ** 2
            syu += a * yf * np.conj(uf)
            a *= FORGET
        half = np.maximum(2, np.round(SMOOTH_REL * np.arange(f.size))).astype(np.int64)
        s_uu = _moving_sum(suu, half).real
        s_yy = _moving_sum(syy, half).real
        s_yu = _moving_sum(syu, half)
        m = 2 * half + 1
        with np.errstate(divide="ignore", invalid="ignore"):
            g = p * np.where(s_uu > 0, s_yu / s_uu, 0.0)
            coh = np.where(s_uu * s_yy > 0, np.abs(s_yu) ** 2 / (s_uu * s_yy), 0.0)
            rel_var = np.clip(1 - coh, 0, None) / (2 * m * np.maximum(coh, 1e-12))
        excited = suu >= np.max(suu) * 10 ** (EXCITATION_DB / 10)
        excited = _moving_sum(excited.astype(np.float64), half).real >= 0.5 * m
        w = np.clip((coh - COHERENCE_MIN) / (1 - COHERENCE_MIN) * 2, 0.0, 1.0) * excited
        w[0] = 0.0
        w[f > 0.45 * self.rate_hz] = 0.0
        return _Learned(f, np.asarray(g, dtype=np.complex128), rel_var, w)

    def _learned_at(
        self, f: NDArray[np.float64]
    ) -> tuple[NDArray[np.complex128], NDArray[np.float64], NDArray[np.float64]]:
        le = self._learned
        assert le is not None
        g = np.interp(f, le.f_hz, le.g.real) + 1j * np.interp(f, le.f_hz, le.g.imag)
        return (
            np.asarray(g, dtype=np.complex128),
            np.interp(f, le.f_hz, le.rel_var),
            np.interp(f, le.f_hz, le.weight),
        )

    def weight(self, f_hz: ArrayLike) -> NDArray[np.float64]:
        """Where a drive may be corrected: 1 inside the bands, 0 outside.

        Parameters
        ----------
        f_hz : array_like, shape (m,)
            Frequencies, Hz.

        Returns
        -------
        ndarray, shape (m,)
            ``max(band weight, learned weight)``, in [0, 1].
        """
        f = np.abs(np.atleast_1d(np.asarray(f_hz, dtype=np.float64)))
        w = self.band.weight(f)
        if self._asymptote_active:
            w = np.where(f < self.band.lo_hz, 1.0, w)
        if self._learned is not None:
            w = np.maximum(w, self._learned_at(f)[2])
        return np.asarray(w, dtype=np.float64)

    def response(self, f_hz: ArrayLike) -> NDArray[np.complex128]:
        """The estimate's frequency response P(f).

        Parameters
        ----------
        f_hz : array_like, shape (m,)
            Frequencies, Hz.

        Returns
        -------
        ndarray of complex, shape (m,)
            mm/mm.
        """
        f = np.abs(np.atleast_1d(np.asarray(f_hz, dtype=np.float64)))
        p = self.model.frequency_response(f)
        if self._learned is None and not self._asymptote_active:
            return p  # the bare model: no band weight needed
        inside = self.band.weight(f)
        if self._learned is None:
            return np.asarray(inside * p + (1 - inside) * self._outside(f, p), np.complex128)
        g, var, w = self._learned_at(f)
        with np.errstate(divide="ignore", invalid="ignore"):
            rho = np.where(np.abs(p) > 0, g / p, 1.0)
            d2 = np.abs(rho - 1) ** 2
            shrink = np.where(d2 > 0, np.clip(1 - var / d2, 0.0, 1.0), 0.0)
        rho_s = 1 + (rho - 1) * shrink * (w > 0)
        inner = p * rho_s
        # outside the model's band the plays' own FRF, where it counts; below
        # it, where they do not, the position loop's DC asymptote
        out = np.where(w > 0, g, self._outside(f, p))
        return np.asarray(inside * inner + (1 - inside) * out, dtype=np.complex128)

    @property
    def _asymptote_active(self) -> bool:
        """The DC asymptote applies now: after a play, or from the start when asked."""
        return self.low_asymptote and (bool(self._plays) or self._asymptote_from_start)

    def simulate(self, drive: ArrayLike) -> NDArray[np.float64]:
        """The estimate's response (:meth:`response`) applied to the whole of `drive`.

        Unlike :meth:`predict` it does not start from the latest play: with
        ``learn=False`` it is the plant the model iterations iterate on.

        Parameters
        ----------
        drive : array_like, shape (n,)
            mm.

        Returns
        -------
        ndarray, shape (n,)
            mm: :meth:`response` applied to `drive` (:meth:`filter`).
        """
        return self.filter(_checks.signal(drive, "drive"), self.response)

    def _outside(self, f: NDArray[np.float64], p: NDArray[np.complex128]) -> NDArray[np.complex128]:
        """`p` (the model at `f`), below the band's lower edge the DC asymptote."""
        if not self.low_asymptote:
            return p
        lo = self.band.lo_hz
        x = f / lo
        if abs(self._p_dc - 1.0) <= STATIC_GAIN_PULL:  # the model's shape, 1 at DC
            low = p * (1.0 + (1.0 / self._p_dc - 1.0) * (1.0 - x))
        else:
            low = 1.0 + (self._p_lo - 1.0) * x
        return np.asarray(np.where(f < lo, low, p), dtype=np.complex128)

    def predict(self, drive: ArrayLike) -> NDArray[np.float64]:
        """The response the estimate expects for `drive`.

        Parameters
        ----------
        drive : array_like, shape (n,)
            mm.

        Returns
        -------
        ndarray, shape (n,)
            mm: before any play, the model's simulation, or :meth:`simulate`
            where the DC asymptote applies from the start; after a play, the
            latest response plus the estimate applied to the drive's change.
        """
        u = _checks.signal(drive, "drive")
        if not self._plays:
            return self.simulate(u) if self._asymptote_active else self.model.simulate(u)
        u0, y0 = self._plays[-1]
        _checks.same_length(u, u0, "drive and the last play")
        return y0 + self.filter(u - u0, self.response)

    def filter(self, x: ArrayLike, resp: object) -> NDArray[np.float64]:
        """Apply a frequency response to a signal, non-circularly (zero-padded FFT).

        Parameters
        ----------
        x : array_like, shape (n,)
            Signal.
        resp : callable
            ``resp(f_hz) -> complex array``, e.g. :meth:`response`.

        Returns
        -------
        ndarray, shape (n,)
        """
        xa = _checks.signal(x, "x")
        n = xa.size
        nfft = sfft.next_fast_len(2 * n + 2 * self.model.nk + 64, real=True)
        f = sfft.rfftfreq(nfft, 1.0 / self.rate_hz)
        h = resp(f)  # type: ignore[operator]
        y = sfft.irfft(sfft.rfft(xa, nfft) * h, nfft)
        # the non-causal part of a two-sided response lands at the end of the buffer
        return np.asarray(y[:n], dtype=np.float64)
