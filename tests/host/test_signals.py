"""Tests of ilcrig.signals: spectra, seeding, taper, scaling, reference set."""

import numpy as np
import pytest

from ilcrig import signals
from ilcrig.errors import InputError

RATE_HZ = 1000.0


def _band_power_fraction(x, lo_hz, hi_hz, rate_hz=RATE_HZ):
    p = np.abs(np.fft.rfft(x)) ** 2
    f = np.fft.rfftfreq(x.size, 1.0 / rate_hz)
    return p[(f >= lo_hz) & (f <= hi_hz)].sum() / p.sum()


def test_reference_set_shapes_rms_and_seed():
    refs = signals.reference_set()
    assert set(refs) == {"multisine", "pink", "road"}
    for name, rms in (("multisine", 1.0), ("pink", 1.5), ("road", 8.0)):
        x = refs[name]
        assert x.shape == (20000,)
        np.testing.assert_allclose(np.sqrt(np.mean(x ** 2)), rms, rtol=1e-12)
        assert x[0] == 0.0 and x[-1] == 0.0  # tapered
    again = signals.reference_set()
    for name in refs:
        np.testing.assert_array_equal(refs[name], again[name])
    other = signals.reference_set(seed=1)
    assert not np.allclose(refs["pink"], other["pink"])


def test_multisine_flat_band_periodic_low_crest():
    x = signals.multisine(RATE_HZ, 20.0, band_hz=(0.5, 100.0), seed=3)
    spec = np.abs(np.fft.rfft(x))
    f = np.fft.rfftfreq(x.size, 1.0 / RATE_HZ)
    inband = (f >= 0.5) & (f <= 100.0)
    np.testing.assert_allclose(spec[inband], spec[inband][0], rtol=1e-9)
    assert spec[~inband].max() < 1e-9 * spec[inband][0]
    crest = np.max(np.abs(x)) / np.sqrt(np.mean(x ** 2))
    assert crest < 2.2
    # two periods of a 2 s period are identical
    y = signals.multisine(RATE_HZ, 4.0, period_s=2.0, band_hz=(1.0, 50.0))
    np.testing.assert_array_equal(y[:2000], y[2000:])


def test_multisine_schroeder_and_bad_phases():
    x = signals.multisine(RATE_HZ, 10.0, phases="schroeder", rms_mm=1.0)
    assert np.max(np.abs(x)) < 2.0
    with pytest.raises(InputError, match="phases"):
        signals.multisine(RATE_HZ, 10.0, phases="zero")


def test_pink_noise_slope_and_band():
    x = signals.pink_noise(RATE_HZ, 200.0, band_hz=(0.5, 100.0), seed=0)
    assert _band_power_fraction(x, 0.5, 100.0) > 1 - 1e-12
    # 1/f: equal power per octave, e.g. 2-4 Hz vs 32-64 Hz
    p_lo = _band_power_fraction(x, 2.0, 4.0)
    p_hi = _band_power_fraction(x, 32.0, 64.0)
    np.testing.assert_allclose(p_lo / p_hi, 1.0, rtol=0.15)


def test_road_profile_iso8608_level():
    # Class C, 60 km/h, no band-limit effect between 2 and 20 Hz:
    # power in [f1, f2] = Gd(n0) n0^2 v (1/f1 - 1/f2), m^2.
    x_mm = signals.road_profile(RATE_HZ, 400.0, road_class="C", speed_kmh=60.0,
                                highpass_hz=0.05, lowpass_hz=None, seed=2)
    p = np.abs(np.fft.rfft(x_mm)) ** 2
    f = np.fft.rfftfreq(x_mm.size, 1.0 / RATE_HZ)
    sel = (f >= 2.0) & (f <= 20.0)
    measured_mm2 = 2.0 * p[sel].sum() / x_mm.size ** 2
    v = 60.0 / 3.6
    expected_mm2 = 1e6 * 256e-6 * 0.1 ** 2 * v * (1 / 2.0 - 1 / 20.0)
    np.testing.assert_allclose(measured_mm2, expected_mm2, rtol=0.01)
    # each class is 4x the PSD of the one before: 2x the rms
    a = signals.road_profile(RATE_HZ, 20.0, road_class="B", seed=0)
    b = signals.road_profile(RATE_HZ, 20.0, road_class="C", seed=0)
    np.testing.assert_allclose(b, 2.0 * a, rtol=1e-12)
    with pytest.raises(InputError, match="road_class"):
        signals.road_profile(RATE_HZ, 20.0, road_class="Z")


def test_road_profile_highpass_respects_stroke():
    x = signals.road_profile(RATE_HZ, 20.0, rms_mm=8.0, taper_s=0.5)
    assert _band_power_fraction(x, 0.0, 0.25) < 0.02
    assert np.max(np.abs(x)) < 125.0


def test_taper_and_scale():
    x = np.ones(1000)
    y = signals.taper(x, RATE_HZ, 0.1)
    assert y[0] == 0.0 and y[-1] == 0.0
    np.testing.assert_array_equal(y[100:900], 1.0)
    assert np.all(np.diff(y[:100]) > 0)
    np.testing.assert_allclose(np.max(np.abs(signals.scale(y, peak_mm=7.0))), 7.0)
    with pytest.raises(InputError, match="not both"):
        signals.scale(y, rms_mm=1.0, peak_mm=1.0)
    with pytest.raises(InputError, match="does not fit"):
        signals.taper(x, RATE_HZ, 0.6)
    with pytest.raises(ValueError, match="all-zero"):
        signals.scale(np.zeros(10), rms_mm=1.0)
