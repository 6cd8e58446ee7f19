"""Seeded test signals: multisine, pink noise, ISO 8608 road profiles.

Every generator returns a 1-D float64 array of shape ``(n,)`` in mm with
``n = round(duration_s * rate_hz)``, sampled at `rate_hz`. All randomness comes
from ``numpy.random.default_rng(seed)``, so the same arguments give the same
samples. Each generator can taper (raised-cosine ramp in and out over
`taper_s`) and then scale to an rms or a peak in mm; scaling comes *after*
the taper, so the returned signal has exactly the requested rms or peak.

:func:`reference_set` builds the project's standard references, used by the
firmware calibration, the host tests and the demo.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ilcrig import _checks
from ilcrig.errors import InputError

__all__ = [
    "ISO8608_GD_N0_M3",
    "ISO8608_N0_CYCLES_M",
    "STANDARD_RMS_MM",
    "multisine",
    "multisine_lines",
    "multisine_realisations",
    "pink_noise",
    "reference_set",
    "road_profile",
    "scale",
    "taper",
]

#: ISO 8608 reference spatial frequency n0, cycles/m.
ISO8608_N0_CYCLES_M = 0.1
#: ISO 8608 geometric-mean displacement PSD G_d(n0) per class, m^3.
ISO8608_GD_N0_M3 = {c: 16e-6 * 4.0**i for i, c in enumerate("ABCDEFGH")}
#: Rms of each standard reference, mm: what the default rig (an 850-class
#: hydraulic rig, hil/plants/default.ini) plays within its capacity. The paper
#: gives no amplitudes; docs/calibration.md has the reasoning.
STANDARD_RMS_MM = {"multisine": 1.0, "pink": 1.5, "road": 8.0}


def _n_samples(rate_hz: float, duration_s: float) -> int:
    return _checks.n_samples(rate_hz, duration_s)


def _band(band_hz: tuple[float, float], rate_hz: float) -> tuple[float, float]:
    return _checks.band(band_hz, "band_hz", rate_hz)


def taper(x: ArrayLike, rate_hz: float, taper_s: float) -> NDArray[np.float64]:
    """Ramp a signal in and out with a raised-cosine (half-Hann) window.

    Parameters
    ----------
    x : array_like, shape (n,)
        Signal, mm.
    rate_hz : float
        Sample rate, Hz.
    taper_s : float
        Length of each ramp, s. 0 returns a copy. Both ramps together must
        fit in the signal.

    Returns
    -------
    ndarray, shape (n,)
        Tapered copy: sample 0 and sample n-1 are exactly 0 when
        ``taper_s > 0``.
    """
    xa = _checks.signal(x, "x").copy()
    rate = _checks.positive(rate_hz, "rate_hz")
    taper_s = _checks.real(taper_s, "taper_s", lo=0.0)
    m = int(round(taper_s * rate))
    if m == 0:
        return xa
    if 2 * m > xa.size:
        raise InputError(f"taper of {m} samples each side does not fit in {xa.size} samples")
    w = 0.5 * (1.0 - np.cos(np.pi * np.arange(m) / m))
    xa[:m] *= w
    xa[xa.size - m :] *= w[::-1]
    return xa


def scale(
    x: ArrayLike, *, rms_mm: float | None = None, peak_mm: float | None = None
) -> NDArray[np.float64]:
    """Scale a signal to a given rms or peak.

    Parameters
    ----------
    x : array_like, shape (n,)
        Signal, mm (any scale). Must not be all zeros.
    rms_mm : float, optional
        Target root-mean-square, mm.
    peak_mm : float, optional
        Target largest absolute value, mm. Give exactly one of `rms_mm`,
        `peak_mm`; with neither, `x` is returned unchanged (as a copy).

    Returns
    -------
    ndarray, shape (n,)
        Scaled copy, mm.
    """
    xa = _checks.signal(x, "x").copy()
    if rms_mm is not None and peak_mm is not None:
        raise InputError("give rms_mm or peak_mm, not both")
    if rms_mm is None and peak_mm is None:
        return xa
    if rms_mm is not None:
        target = _checks.positive(rms_mm, "rms_mm")
        now = float(np.sqrt(np.mean(xa * xa)))
    else:
        target = _checks.positive(peak_mm, "peak_mm")
        now = float(np.max(np.abs(xa)))
    if now == 0.0:
        raise InputError("cannot scale an all-zero signal")
    return xa * (target / now)


def _finish(
    x: NDArray[np.float64],
    rate_hz: float,
    taper_s: float,
    rms_mm: float | None,
    peak_mm: float | None,
) -> NDArray[np.float64]:
    return scale(taper(x, rate_hz, taper_s), rms_mm=rms_mm, peak_mm=peak_mm)


def multisine_lines(
    rate_hz: float, period_s: float, band_hz: tuple[float, float]
) -> NDArray[np.float64]:
    """Frequencies of the excited lines of a multisine, Hz.

    The lines are the multiples of ``1 / period_s`` inside `band_hz`
    (inclusive), excluding DC and Nyquist.

    Parameters
    ----------
    rate_hz : float
        Sample rate, Hz.
    period_s : float
        Period of the multisine, s.
    band_hz : (float, float)
        Lowest and highest excited frequency, Hz.

    Returns
    -------
    ndarray, shape (k,)
        Line frequencies, Hz.
    """
    n = _n_samples(rate_hz, period_s)
    lo, hi = _band(band_hz, rate_hz)
    df = rate_hz / n
    k = np.arange(1, (n - 1) // 2 + 1)
    f = k * df
    eps = 1e-9 * df
    return np.asarray(f[(f >= lo - eps) & (f <= hi + eps)], dtype=np.float64)


def multisine(
    rate_hz: float,
    duration_s: float,
    *,
    band_hz: tuple[float, float] = (0.5, 100.0),
    period_s: float | None = None,
    phases: str = "random",
    crest_iterations: int = 40,
    rms_mm: float | None = None,
    peak_mm: float | None = None,
    taper_s: float = 0.0,
    seed: int = 0,
) -> NDArray[np.float64]:
    """Periodic multisine with a flat amplitude spectrum over a band.

    The period is `period_s` (default: the whole duration), so the excited
    lines are the multiples of ``1 / period_s`` in `band_hz`, all with the
    same amplitude. Without a taper every period is identical, which is what
    :func:`ilcrig.frf.multisine_frf` needs for its exact per-bin estimate.

    Parameters
    ----------
    rate_hz : float
        Sample rate, Hz.
    duration_s : float
        Length, s. Should be a whole number of periods.
    band_hz : (float, float), optional
        Lowest and highest excited frequency, Hz. Default 0.5-100 Hz.
    period_s : float, optional
        Period, s. Default `duration_s`.
    phases : {"random", "schroeder"}, optional
        ``"random"``: seeded uniform random phases, then `crest_iterations`
        rounds of clip-and-restore crest-factor reduction (the amplitude
        spectrum stays exactly flat; typical crest factor about 2.0).
        ``"schroeder"``: Schroeder's phases ``-pi k (k-1) / K`` (deterministic,
        crest factor about 1.7 for a flat spectrum; `seed` is unused).
    crest_iterations : int, optional
        Rounds of crest-factor reduction for random phases (0 disables).
    rms_mm, peak_mm : float, optional
        Scale to this rms or peak, mm (after the taper). Default: unit
        amplitude per line.
    taper_s : float, optional
        Raised-cosine ramp in and out, s. Default 0 (keeps periodicity).
    seed : int, optional
        Seed of the random phases.

    Returns
    -------
    ndarray, shape (n,)
        The multisine, mm.
    """
    n = _n_samples(rate_hz, duration_s)
    per = duration_s if period_s is None else period_s
    n_per = _n_samples(rate_hz, per)
    phases = _checks.one_of(phases, "phases", ("random", "schroeder"))
    crest_iterations = _checks.integer(crest_iterations, "crest_iterations", lo=0, hi=10_000)
    seed = _checks.seed(seed)
    f = multisine_lines(rate_hz, per, band_hz)
    if f.size == 0:
        raise InputError(f"no multisine line of a {per} s period falls in {band_hz} Hz")
    k = np.rint(f * n_per / rate_hz).astype(int)
    if phases == "random":
        phi = np.random.default_rng(seed).uniform(-np.pi, np.pi, k.size)
    elif phases == "schroeder":
        j = np.arange(1, k.size + 1)
        phi = -np.pi * j * (j - 1) / k.size
    else:
        raise InputError(f"phases must be 'random' or 'schroeder', got {phases!r}")
    spec = np.zeros(n_per // 2 + 1, dtype=complex)
    amp = n_per / 2.0
    spec[k] = amp * np.exp(1j * phi)
    x = np.fft.irfft(spec, n_per)
    if phases == "random":
        for _ in range(int(crest_iterations)):
            rms = np.sqrt(np.mean(x * x))
            clipped = np.clip(x, -1.5 * rms, 1.5 * rms)
            ph = np.angle(np.fft.rfft(clipped)[k])
            spec[k] = amp * np.exp(1j * ph)
            x = np.fft.irfft(spec, n_per)
    x = np.resize(x, n)
    return _finish(x, rate_hz, taper_s, rms_mm, peak_mm)


def multisine_realisations(
    rate_hz: float,
    period_s: float,
    periods: int,
    realisations: int,
    *,
    band_hz: tuple[float, float] = (0.5, 100.0),
    rms_mm: float | None = None,
    seed: int = 0,
) -> NDArray[np.float64]:
    """Random-phase realisations of a periodic multisine, for the robust BLA.

    Every realisation has the same flat amplitude spectrum on the lines of
    :func:`multisine_lines` and its own independent uniform random phases (no
    crest-factor reduction, which would couple the phases; no taper), repeated
    for `periods` periods, so each row is exactly periodic. This is the input
    :func:`ilcrig.frf.robust_bla` expects. Unlike the other generators it
    returns a 2-D array, one realisation per row.

    Parameters
    ----------
    rate_hz : float
        Sample rate, Hz.
    period_s : float
        Period, s; ``n_per = round(period_s * rate_hz)`` samples.
    periods : int
        Periods per realisation, P >= 1.
    realisations : int
        Number of realisations, M >= 1.
    band_hz : (float, float), optional
        Lowest and highest excited frequency, Hz. Default 0.5-100 Hz.
    rms_mm : float, optional
        Rms of every realisation, mm (one common scale factor: the rms of a
        multisine depends on its amplitudes only). Default: unit amplitude per
        line.
    seed : int, optional
        Seed of the phases.

    Returns
    -------
    ndarray, shape (M, P * n_per)
        One realisation per row, mm.
    """
    n_per = _n_samples(rate_hz, period_s)
    seed = _checks.seed(seed)
    counts = {"periods": periods, "realisations": realisations}
    for name, value in counts.items():
        if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 1:
            raise InputError(f"{name} must be a positive integer, got {value!r}")
    f = multisine_lines(rate_hz, period_s, band_hz)
    if f.size == 0:
        raise InputError(f"no multisine line of a {period_s} s period falls in {band_hz} Hz")
    k = np.rint(f * n_per / rate_hz).astype(int)
    if int(realisations) * int(periods) * n_per > _checks.MAX_SAMPLES:
        raise InputError(
            f"{realisations} realisations of {periods} periods of {n_per} samples are more "
            f"than {_checks.MAX_SAMPLES} samples"
        )
    phi = np.random.default_rng(seed).uniform(-np.pi, np.pi, (int(realisations), k.size))
    spec = np.zeros((int(realisations), n_per // 2 + 1), dtype=complex)
    spec[:, k] = (n_per / 2.0) * np.exp(1j * phi)
    x = np.fft.irfft(spec, n_per, axis=1)
    if rms_mm is not None:
        x *= _checks.positive(rms_mm, "rms_mm") / np.sqrt(k.size / 2.0)
    return np.tile(x, (1, int(periods)))


def pink_noise(
    rate_hz: float,
    duration_s: float,
    *,
    band_hz: tuple[float, float] = (0.5, 100.0),
    rms_mm: float | None = None,
    peak_mm: float | None = None,
    taper_s: float = 0.0,
    seed: int = 0,
) -> NDArray[np.float64]:
    """Gaussian pink noise: PSD proportional to 1/f inside a band, zero outside.

    White Gaussian noise is shaped in the frequency domain over the whole
    record: every FFT bin inside `band_hz` gets a complex Gaussian coefficient
    with variance proportional to ``1/f``; all other bins are zero.

    Parameters
    ----------
    rate_hz : float
        Sample rate, Hz.
    duration_s : float
        Length, s.
    band_hz : (float, float), optional
        Band edges, Hz. Default 0.5-100 Hz.
    rms_mm, peak_mm : float, optional
        Scale to this rms or peak, mm (after the taper). Default: unit rms
        before the taper.
    taper_s : float, optional
        Raised-cosine ramp in and out, s.
    seed : int, optional
        Seed of the noise.

    Returns
    -------
    ndarray, shape (n,)
        The noise, mm.
    """
    n = _n_samples(rate_hz, duration_s)
    lo, hi = _band(band_hz, rate_hz)
    seed = _checks.seed(seed)
    f = np.fft.rfftfreq(n, 1.0 / rate_hz)
    inband = (f >= lo) & (f <= hi) & (f > 0)
    if not np.any(inband):
        raise InputError(f"no FFT bin of a {duration_s} s record falls in {band_hz} Hz")
    rng = np.random.default_rng(seed)
    coef = rng.standard_normal(f.size) + 1j * rng.standard_normal(f.size)
    spec = np.zeros(f.size, dtype=complex)
    spec[inband] = coef[inband] / np.sqrt(f[inband])
    x = np.fft.irfft(spec, n)
    x /= np.sqrt(np.mean(x * x))
    return _finish(x, rate_hz, taper_s, rms_mm, peak_mm)


def _road_amplitudes(
    n: int,
    rate_hz: float,
    road_class: str,
    speed_kmh: float,
    highpass_hz: float,
    lowpass_hz: float | None,
    filter_order: int,
) -> NDArray[np.float64]:
    """Cosine amplitudes, mm, of an ISO 8608 road at the n-point FFT lines k >= 1.

    (See :func:`road_profile`; shared with :func:`ilcrig.roads.wheel_tracks`.)
    """
    filter_order = _checks.integer(filter_order, "filter_order", lo=1, hi=20)
    cls = road_class.upper() if isinstance(road_class, str) else ""
    if cls not in ISO8608_GD_N0_M3:
        raise InputError(f"road_class must be one of A..H, got {road_class!r}")
    v_m_s = _checks.positive(speed_kmh, "speed_kmh") / 3.6
    fc_hp = _checks.positive(highpass_hz, "highpass_hz")
    fk = np.fft.rfftfreq(n, 1.0 / rate_hz)[1:]
    df = rate_hz / n
    n_sp = fk / v_m_s
    g_m2_hz = ISO8608_GD_N0_M3[cls] * (n_sp / ISO8608_N0_CYCLES_M) ** -2 / v_m_s
    h = (fk / fc_hp) ** filter_order / np.sqrt(1.0 + (fk / fc_hp) ** (2 * filter_order))
    if lowpass_hz is not None:
        fc_lp = _checks.positive(lowpass_hz, "lowpass_hz")
        h = h / np.sqrt(1.0 + (fk / fc_lp) ** (2 * filter_order))
    amp_mm = 1e3 * np.sqrt(2.0 * g_m2_hz * df) * h
    if n % 2 == 0:
        amp_mm[-1] = 0.0  # no Nyquist line: its cosine would alias the phase
    return np.asarray(amp_mm, dtype=np.float64)


def road_profile(
    rate_hz: float,
    duration_s: float,
    *,
    road_class: str = "C",
    speed_kmh: float = 60.0,
    highpass_hz: float = 0.5,
    lowpass_hz: float | None = 100.0,
    filter_order: int = 4,
    rms_mm: float | None = None,
    peak_mm: float | None = None,
    taper_s: float = 0.0,
    seed: int = 0,
) -> NDArray[np.float64]:
    """Road displacement time history from an ISO 8608 class at a speed.

    ISO 8608 gives the spatial displacement PSD
    ``G_d(n) = G_d(n0) * (n / n0)^-2`` with ``n0 = 0.1`` cycles/m and the
    geometric-mean ``G_d(n0)`` of the class (A = 16e-6 m^3, x4 per class, C =
    256e-6 m^3, H = 262144e-6 m^3). At a speed ``v`` in m/s the temporal
    frequency is ``f = n * v`` and the temporal PSD is
    ``G(f) = G_d(f / v) / v`` in m^2/Hz.

    Synthesis is the ISO 8608 annex method: a sum of cosines at the FFT
    frequencies ``f_k`` with the deterministic amplitudes
    ``sqrt(2 * G(f_k) * df)`` and seeded uniform random phases.

    The ``1/f^2`` spectrum has unbounded displacement at low frequency, more
    than a rig's stroke can play, so the spectrum is band-limited: multiplied
    by the magnitude of a Butterworth high-pass at `highpass_hz` (default
    0.5 Hz, the lower edge of the other references) and low-pass at
    `lowpass_hz` (default 100 Hz), both of `filter_order`, applied with zero
    phase. Class C at 60 km/h band-limited this way has about 9 mm rms, so the
    standard reference's 8 mm rms is close to the physical level.

    Parameters
    ----------
    rate_hz : float
        Sample rate, Hz.
    duration_s : float
        Length, s.
    road_class : {"A", "B", "C", "D", "E", "F", "G", "H"}, optional
        ISO 8608 class. Default "C".
    speed_kmh : float, optional
        Vehicle speed, km/h. Default 60.
    highpass_hz : float, optional
        High-pass corner, Hz (> 0).
    lowpass_hz : float or None, optional
        Low-pass corner, Hz, or None for none (up to Nyquist).
    filter_order : int, optional
        Order of both Butterworth magnitude shapes.
    rms_mm, peak_mm : float, optional
        Scale to this rms or peak, mm (after the taper). Default: the physical
        ISO 8608 level (after band-limiting and taper).
    taper_s : float, optional
        Raised-cosine ramp in and out, s.
    seed : int, optional
        Seed of the phases.

    Returns
    -------
    ndarray, shape (n,)
        Road displacement, mm.
    """
    n = _n_samples(rate_hz, duration_s)
    seed = _checks.seed(seed)
    amp_mm = _road_amplitudes(
        n, rate_hz, road_class, speed_kmh, highpass_hz, lowpass_hz, filter_order
    )
    f = np.fft.rfftfreq(n, 1.0 / rate_hz)
    fk = f[1:]
    phi = np.random.default_rng(seed).uniform(-np.pi, np.pi, fk.size)
    spec = np.zeros(f.size, dtype=complex)
    spec[1:] = (n / 2.0) * amp_mm * np.exp(1j * phi)
    x = np.fft.irfft(spec, n)
    return _finish(x, rate_hz, taper_s, rms_mm, peak_mm)


def reference_set(
    rate_hz: float = 1000, duration_s: float = 20, seed: int = 0
) -> dict[str, NDArray[np.float64]]:
    """The project's standard reference signals.

    - ``"multisine"``: 0.5-100 Hz, random phases with crest-factor
      reduction, 1 mm rms;
    - ``"pink"``: pink noise, 0.5-100 Hz, 1.5 mm rms;
    - ``"road"``: ISO 8608 class C at 60 km/h, band-limited 0.5-100 Hz
      (4th-order Butterworth shapes), 8 mm rms

    (:data:`STANDARD_RMS_MM`);

    each `duration_s` long at `rate_hz`, with a 0.5 s raised-cosine taper in
    and out (the rms is that of the tapered signal), all from `seed`.

    Parameters
    ----------
    rate_hz : float, optional
        Sample rate, Hz. Default 1000.
    duration_s : float, optional
        Length of each signal, s. Default 20.
    seed : int, optional
        Seed shared by the three generators. Default 0.

    Returns
    -------
    dict of str to ndarray, shape (n,)
        Keys ``"multisine"``, ``"pink"``, ``"road"``; values in mm.
    """
    taper_s = 0.5
    return {
        "multisine": multisine(
            rate_hz,
            duration_s,
            band_hz=(0.5, 100.0),
            rms_mm=STANDARD_RMS_MM["multisine"],
            taper_s=taper_s,
            seed=seed,
        ),
        "pink": pink_noise(
            rate_hz,
            duration_s,
            band_hz=(0.5, 100.0),
            rms_mm=STANDARD_RMS_MM["pink"],
            taper_s=taper_s,
            seed=seed,
        ),
        "road": road_profile(
            rate_hz,
            duration_s,
            road_class="C",
            speed_kmh=60.0,
            rms_mm=STANDARD_RMS_MM["road"],
            taper_s=taper_s,
            seed=seed,
        ),
    }
