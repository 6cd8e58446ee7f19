"""ilcrig.band and ilcrig.estimate: the trusted band from data, and learning from plays."""

from __future__ import annotations

import re

import numpy as np
import pytest
from scipy import signal as sps

from ilcrig import arx, ilc, signals
from ilcrig.band import EDGE_RATIO, Band, trusted_band
from ilcrig.errors import InputError
from ilcrig.estimate import PlantEstimate

RATE = 1000.0


def _loop(u: np.ndarray, wn_hz: float = 8.0, zeta: float = 0.7) -> np.ndarray:
    """A position loop: second order, static gain 1, one tick of delay."""
    b, a = sps.bilinear([(2 * np.pi * wn_hz) ** 2],
                        [1, 2 * zeta * 2 * np.pi * wn_hz, (2 * np.pi * wn_hz) ** 2], RATE)
    return sps.lfilter(np.r_[0.0, b], np.r_[a, 0.0], u)


@pytest.fixture(scope="module")
def ident():
    u = signals.multisine(RATE, 20.0, band_hz=(0.5, 100.0), rms_mm=3.0, taper_s=0.5, seed=11)
    y = _loop(u) + 1e-3 * np.random.default_rng(1).standard_normal(u.size)
    return u, y, arx.identify(u, y, rate_hz=RATE)


def test_band_of_a_good_model_reaches_dc_and_the_top_of_the_excitation(ident):
    u, y, model = ident
    b = trusted_band(u, y, model, RATE)
    assert b.lo_hz == 0.0 and re.search(r"static gain is (0\.99\d|1\.00\d)", b.lo_reason)
    assert 99.0 <= b.hi_hz <= 101.0 and ("40 dB down" in b.hi_reason or "coherence" in b.hi_reason)
    assert model.trusted_hz == (b.lo_hz, b.hi_hz)
    assert model.trusted_reason == (b.lo_reason, b.hi_reason)


class _WrongBelow2Hz:
    """The identified model, but 30 % off below 2 Hz (and at DC)."""

    def __init__(self, model):
        self.m, self.rate_hz = model, model.rate_hz

    def frequency_response(self, f):
        f = np.asarray(f, dtype=float)
        return self.m.frequency_response(f) * np.where(f < 2.0, 1.3, 1.0)


def test_a_model_wrong_below_2_hz_is_not_trusted_there(ident):
    u, y, model = ident
    b = trusted_band(u, y, _WrongBelow2Hz(model), RATE)
    assert 1.9 <= b.lo_hz <= 2.5, b
    assert "model and FRF differ by 30%" in b.lo_reason


def test_incoherent_response_ends_the_band(ident):
    u, y, model = ident
    noisy = y + sps.lfilter(*sps.butter(4, 40.0, "high", fs=RATE),
                            0.3 * np.random.default_rng(2).standard_normal(y.size))
    b = trusted_band(u, noisy, arx.identify(u, noisy, rate_hz=RATE), RATE)
    assert b.hi_hz < 60.0 and "coherence" in b.hi_reason


def test_weight_is_one_inside_zero_outside():
    b = Band(2.0, 50.0)
    f = np.array([0.0, 2.0 / EDGE_RATIO - 1e-6, 1.95, 2.0, 10.0, 50.0, 52.0,
                  50.0 * EDGE_RATIO + 1e-6, 400.0])
    w = b.weight(f)
    assert w[0] == 0 and w[1] == 0 and 0 < w[2] < 1
    assert np.all(w[3:6] == 1) and 0 < w[6] < 1 and w[7] == 0 and w[8] == 0
    with pytest.raises(InputError, match="lo_hz < hi_hz"):
        Band(5.0, 5.0)


def test_outside_the_band_the_drive_is_left_as_it_was(ident):
    _, _, model = ident
    r = signals.pink_noise(RATE, 10.0, band_hz=(0.5, 150.0), rms_mm=3.0, taper_s=0.5, seed=4)
    band = Band(5.0, 40.0)
    res = ilc.iterate(r, _loop, model, band=band, iterations=2, min_improvement=None,
                      model_update=False)
    for d in res.drives[1:]:
        spec = np.abs(np.fft.rfft(d - r)) ** 2
        f = np.fft.rfftfreq(r.size, 1 / RATE)
        inside = spec[(f >= band.lo_hz) & (f <= band.hi_hz)].sum()
        outside = spec[(f < band.lo_hz / EDGE_RATIO / 1.05) | (f > band.hi_hz * EDGE_RATIO * 1.05)]
        assert outside.sum() <= 1e-5 * inside  # only the end ramps' leakage


def test_learning_leaves_a_correct_model_alone_and_learns_a_wrong_gain(ident):
    u, y, model = ident
    r = signals.pink_noise(RATE, 10.0, band_hz=(0.5, 100.0), rms_mm=5.0, taper_s=0.5, seed=5)
    f = np.array([1.0, 5.0, 20.0, 60.0])
    same = PlantEstimate(model)
    same.add_play(r, model.simulate(r))
    np.testing.assert_allclose(same.response(f), model.frequency_response(f), rtol=1e-3)
    wrong = PlantEstimate(model)
    wrong.add_play(r, 1.08 * model.simulate(r))  # the rig is 8 % more than the model
    np.testing.assert_allclose(np.abs(wrong.response(f) / model.frequency_response(f)), 1.08,
                               rtol=0.01)
    assert wrong.weight(np.array([0.3]))[0] == pytest.approx(1.0)  # band reaches DC here


def test_learning_extends_the_band_where_the_plays_excite(ident):
    u, y, model = ident
    narrow = Band(5.0, 40.0)
    est = PlantEstimate(model, narrow)
    assert est.weight(np.array([1.0, 80.0])).tolist() == [0.0, 0.0]
    r = signals.pink_noise(RATE, 10.0, band_hz=(0.5, 100.0), rms_mm=5.0, taper_s=0.5, seed=5)
    est.add_play(r, _loop(r))
    assert est.weight(np.array([1.0, 80.0])).min() > 0.9
    assert est.weight(np.array([300.0]))[0] == 0.0  # nothing played there


def test_below_the_band_a_rig_play_uses_the_position_loops_dc_asymptote(ident):
    """A band from 5 Hz, and a rig whose response below 0.5 Hz is not coherent
    with its drive (a slow wander, as seal friction and flow asymmetry give):
    after one play the estimate there is the loop's asymptote, 1 at DC, meeting
    the model at the band's edge (the model's shape, its gain pulled to 1; the
    straight line for a model whose static gain is far from 1), and the rig's
    slow error is corrected. Plays on the model itself (``learn=False``) and
    the estimate before any play stay as they were, unless the asymptote is
    asked for from the start (``low_asymptote=True``, the model iterations)."""
    _, _, model = ident
    narrow = Band(5.0, 100.0)
    r = signals.pink_noise(RATE, 10.0, band_hz=(0.5, 40.0), rms_mm=2.0, taper_s=0.5, seed=5)
    t = np.arange(r.size) / RATE
    wander = 0.3 * np.sin(2 * np.pi * 0.3 * t) * np.sin(2 * np.pi * 0.05 * t)

    def rig(u):
        return _loop(u) + wander

    est = PlantEstimate(model, narrow)
    assert est.weight(np.array([1.0]))[0] == 0.0  # nothing played yet
    est.add_play(r, rig(r))
    assert est.weight(np.array([0.0, 0.3, 1.0, 4.0])).tolist() == [1.0, 1.0, 1.0, 1.0]
    p0, p03, p25, p_lo = model.frequency_response(np.array([0.0, 0.3, 2.5, 5.0]))
    low = est.response(np.array([0.0, 0.3]))
    np.testing.assert_allclose(low, [1.0, p03 * (1 + (1 / p0 - 1) * (1 - 0.3 / 5.0))], atol=1e-9)
    frozen = PlantEstimate(model, narrow, learn=False)
    frozen.add_play(r, rig(r))
    assert frozen.weight(np.array([1.0]))[0] == 0.0
    from_start = PlantEstimate(model, narrow, learn=False, low_asymptote=True)
    assert from_start.weight(np.array([0.0, 1.0, 4.0])).tolist() == [1.0, 1.0, 1.0]
    np.testing.assert_allclose(from_start.response(np.array([0.0, 0.3])), low, atol=1e-9)
    # a model whose static gain is far from 1 (0.4): the straight line to its edge
    off = arx.ArxModel(a=model.a, b=0.4 * model.b, nk=model.nk, rate_hz=RATE)
    far = PlantEstimate(off, narrow, learn=False, low_asymptote=True)
    np.testing.assert_allclose(far.response(np.array([0.0, 0.3])),
                               [1.0, 1 + (0.4 * p_lo - 1) * 0.3 / 5.0], atol=1e-9)
    # a static gain 10 % off (0.9 p0): the model's shape, pulled to 1 at DC and
    # meeting the model at the edge
    low_gain = arx.ArxModel(a=model.a, b=0.9 * model.b, nk=model.nk, rate_hz=RATE)
    pulled = PlantEstimate(low_gain, narrow, learn=False, low_asymptote=True)
    np.testing.assert_allclose(
        pulled.response(np.array([0.0, 2.5, 5.0])),
        [1.0, 0.9 * p25 * (1 + (1 / (0.9 * p0) - 1) * 0.5), 0.9 * p_lo], atol=1e-9)
    # on a rig, asked for from the start: active before any play, and the first
    # play is predicted by the estimate the model iterations iterated on
    rig_start = PlantEstimate(model, narrow, low_asymptote=True)
    assert rig_start.weight(np.array([1.0]))[0] == 1.0
    np.testing.assert_allclose(rig_start.predict(r), from_start.simulate(r), atol=1e-12)
    default = PlantEstimate(model, narrow)  # by default: the model's own simulation
    np.testing.assert_allclose(default.predict(r), model.simulate(r), atol=1e-12)
    assert np.max(np.abs(rig_start.predict(r) - model.simulate(r))) > 1e-3  # they differ

    corr = ilc.Corrector(r, model, band=narrow)
    u = ilc.iterate(r, model.simulate, model, band=narrow, model_update=False).drive  # rig 0
    fits = []
    for _ in range(3):
        fits.append(corr.record(u, rig(u)))
        u = corr.next_drive()
    fits.append(corr.record(u, rig(u)))
    print(fits)
    assert fits[0] < 99.0 and fits[-1] > 99.9, fits
