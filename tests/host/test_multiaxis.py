"""Multi-axis correction on the four-poster reference plant (ilcrig._fourposter).

The rig: a 7-DOF mid-size car on four platens, each under one of today's
single-axis position loops; the responses are the four spindle vertical
accelerations (m/s^2), remote from the drives (platen position commands, mm).
It is identified from the built-in orthogonal multisines (4 experiments of 3 x
10 s), then two targets are corrected, 20 s each:

- **road**: the spindle accelerations of the same car driven over four
  correlated ISO 8608 class C tracks at 60 km/h (left/right coherence of an
  isotropic road, rear = front delayed by wheelbase / speed);
- **pink**: four independent pink-noise accelerations, 2-50 Hz, 8 m/s^2 rms.

Each is corrected by MIMO ILC (3 model iterations, then rig 0 .. rig 3) and,
with the same plays, by per-channel single-axis ILC (the diagonal of the same
FRF); the table goes to the test log with the measured coupling. Asserted:
MIMO >= 99 % on every channel by rig 3 on both targets; a 2-drive, 3-response
axle rig (n_u != n_y) by the pseudo-inverse; a deliberately mismatched model
refused before any play.
"""

from __future__ import annotations

import numpy as np
import pytest

from ilcrig import _fourposter as fp
from ilcrig import mimo, multiaxis, roads
from ilcrig.errors import ConvergenceError, ConvergenceWarning, LimitError

RATE = 1000.0
DURATION_S = 20.0
INPUTS = tuple(f"{c}_mm" for c in fp.CORNERS)
OUTPUTS = tuple(f"{c}_m/s2" for c in fp.CORNERS)


def _row(name, how, plays):
    cells = " | ".join(" ".join(f"{f:7.3f}" for f in p.fits) for p in plays)
    return f"{name:5} {how:12} | {cells}"


@pytest.fixture(scope="module")
def four_poster():
    model, _ = multiaxis.identify_rig(fp.FourPoster(seed=1), 4, RATE, inputs=INPUTS,
                                      outputs=OUTPUTS)
    refs = fp.targets(RATE, DURATION_S)
    runs = {}
    for key, r in refs.items():
        runs[key, "mimo"] = multiaxis.run_correction(r, model, fp.FourPoster(seed=2))
        runs[key, "per-channel"] = multiaxis.run_per_channel(r, model, fp.FourPoster(seed=2))
    cp = mimo.coupling(model)
    band = (cp["f_hz"] >= 0.5) & (cp["f_hz"] <= 60.0)
    lines = [model.describe(),
             "row dominance sum_j!=i |H_ij| / |H_ii|, median / max over 0.5-60 Hz: "
             + ", ".join(f"{o} {np.median(cp['ratio'][band, i]):.2f} / "
                         f"{np.max(cp['ratio'][band, i]):.2f}" for i, o in enumerate(OUTPUTS)),
             "target correction         | rig 0 (fl fr rl rr)           | rig 1 ... | rig 3"]
    for (key, how), res in runs.items():
        lines.append(_row(key, how, [p for p in res.plays if p.source == "rig"]))
    # the coupling in energy: the response the cross paths carry on the MIMO road drive
    off = mimo.MimoModel(model.f_hz, model.H * (1 - np.eye(4)), model.coherence, model.bands,
                         RATE)
    u = runs["road", "mimo"].drive
    cross = mimo.MimoEstimate(off, learn=False).predict(u)
    full = mimo.MimoEstimate(model, learn=False).predict(u)
    lines.append("cross paths on the road drive, rms % of each response: "
                 + " ".join(f"{100 * np.std(cross[:, i]) / np.std(full[:, i]):.1f}"
                            for i in range(4)))
    print("\n" + "\n".join(lines))
    return model, refs, runs


def _by(res, k):
    rig = [p for p in res.plays if p.source == "rig"][: k + 1]
    return np.max([p.fits for p in rig], axis=0)  # per channel, best of rig 0..k


def test_mimo_reaches_99_on_every_channel_by_rig_3(four_poster):
    _, _, runs = four_poster
    for key in ("road", "pink"):
        res = runs[key, "mimo"]
        best = max((p for p in res.plays if p.source == "rig"), key=lambda p: p.worst)
        rig = [p for p in res.plays if p.source == "rig"]
        assert len(rig) == 4 and rig.index(best) <= 3
        assert best.worst >= 99.0, f"{key}: {[p.fits for p in rig]}"
        model = [p for p in res.plays if p.source == "model"]
        assert len(model) == 4 and model[-1].worst >= 99.5  # on the model


def test_the_model_has_one_trusted_band_per_response(four_poster):
    model, _, _ = four_poster
    assert model.n_u == model.n_y == 4
    for b in model.bands:
        assert b.lo_hz <= 0.6 and b.hi_hz >= 60.0, b.describe()
    assert np.all(model.coherence[(model.f_hz > 1) & (model.f_hz < 60)] > 0.99)


def test_a_mismatched_model_is_refused_before_any_play(four_poster):
    model, refs, _ = four_poster
    swapped = mimo.MimoModel(model.f_hz, model.H[:, [1, 0, 2, 3]], model.coherence,
                             model.bands, RATE, model.inputs, model.outputs)
    calls = []

    def rig(u):
        calls.append(1)
        return fp.FourPoster()(u)

    chk = mimo.convergence_check(swapped, gain=1.0, plant=model)
    assert not chk.ok and chk.sup > 1.0
    with pytest.raises(ConvergenceError, match="monotonic-convergence condition fails"):
        mimo.iterate(refs["road"], rig, swapped, check_plant=model)
    with pytest.raises(ConvergenceError, match="condition fails"):
        mimo.iterate(refs["road"], rig, model, gain=2.5)
    assert calls == []
    assert mimo.convergence_check(model, gain=1.0).ok
    with pytest.warns(ConvergenceWarning, match="condition fails"):
        mimo.iterate(refs["road"], rig, swapped, check_plant=model, iterations=0,
                     on_divergence="warn")


def test_limits_per_channel_and_warp_refuse_before_the_play(four_poster):
    model, refs, runs = four_poster
    u = runs["road", "mimo"].drive
    warp = (u[:, 0] - u[:, 1]) - (u[:, 2] - u[:, 3])
    limit = mimo.DriveLimits(differential=(mimo.Differential("warp", (1, -1, -1, 1),
                                                            0.5 * np.max(np.abs(warp))),),
                             names=INPUTS)
    calls = []
    with pytest.raises(LimitError, match="warp limit at sample"):
        mimo.iterate(refs["road"], lambda d: calls.append(1), model, initial_drive=u,
                     limits=limit)
    narrow = mimo.DriveLimits(channels=(mimo.DEFAULT_LIMITS,) * 2 + (
        mimo.Limits(stroke_mm=np.max(np.abs(u[:, 2]))),) + (mimo.DEFAULT_LIMITS,),
        names=INPUTS)
    with pytest.raises(LimitError, match=r"stroke \(rl_mm\) limit"):
        mimo.iterate(refs["road"], lambda d: calls.append(1), model, initial_drive=u,
                     limits=narrow)
    assert calls == []


class AxleRig:
    """Two platens under the front axle (the rear wheels on the floor); responses: the
    front spindles and the body's front-left corner (n_u = 2, n_y = 3)."""

    def __init__(self, seed):
        self.rig = fp.FourPoster(seed=seed)

    def __call__(self, u):
        p = np.column_stack([self.rig.platens(np.column_stack([u, 0 * u]))[:, :2],
                             np.zeros((u.shape[0], 2))])
        acc = fp.simulate_car(p, RATE, body=True)
        rng = np.random.default_rng(self.rig.seed + self.rig.plays)
        self.rig.plays += 1
        return acc[:, [0, 1, 4]] + fp.NOISE_M_S2 * rng.standard_normal((u.shape[0], 3))


def test_two_drives_three_responses_by_the_pseudo_inverse():
    outputs = ("fl_m/s2", "fr_m/s2", "body_fl_m/s2")
    model, _ = multiaxis.identify_rig(AxleRig(1), 2, RATE, inputs=INPUTS[:2], outputs=outputs)
    assert (model.n_u, model.n_y) == (2, 3)
    road = roads.wheel_tracks(RATE, DURATION_S, seed=4)
    road[:, 2:] = 0.0
    r = fp.simulate_car(road, RATE, body=True)[:, [0, 1, 4]]
    res = multiaxis.run_correction(r, model, AxleRig(2))
    rig = [p for p in res.plays if p.source == "rig"]
    print("\naxle rig 2 drives x 3 responses (fl, fr, body fl), rig 0 .. rig 3: "
          + " | ".join(" ".join(f"{f:.3f}" for f in p.fits) for p in rig))
    assert max(p.worst for p in rig) >= 99.0
    # an unreachable third target: the least-squares compromise, no divergence
    bad = r.copy()
    bad[:, 2] = np.roll(bad[:, 2], 500)
    out = mimo.iterate(bad, AxleRig(3), model, iterations=2, min_improvement=None)
    assert all(np.all(np.isfinite(h)) for h in out.history)


class _WarpRig:
    """A rig stub of four axes whose target has a 20 mm warp on (1, -1, -1, 1)."""

    axes = 4

    def read_param(self, name, axis=1):
        values = {"LIMIT_STROKE": 250.0, "LIMIT_VELOCITY": 9000.0, "LIMIT_ACCELERATION": 1e7,
                  "LIMIT_WARP": 20.0, "RATE_HZ": 500.0}
        if name == "WARP_WEIGHT":
            return (1.0, -1.0, -1.0, 1.0)[axis - 1]
        return values[name]


def test_the_rigs_warp_limit_and_the_built_in_stimulus_within_it():
    """rig_limits reads the target's warp (LIMIT_WARP on the axes' WARP_WEIGHT), less
    the drive's wire rounding (4 x 0.005 mm); within_differential scales the
    built-in multisines to 80 % of it, and a drive beyond it is refused."""
    lim = multiaxis.rig_limits(_WarpRig())
    (warp,) = lim.differential
    assert warp.name == "warp" and warp.weights == (1.0, -1.0, -1.0, 1.0)
    assert warp.max_mm == pytest.approx(20.0 - 4 * 0.005)
    u, _ = multiaxis.identification_drives(4, 500.0, period_s=2.0)
    peak = np.max(np.abs(u @ np.array(warp.weights)))
    assert peak > 20.0  # the built-in level alone would twist the car beyond it
    v, scale = multiaxis.within_differential(u, lim)
    assert scale == pytest.approx(0.8 * warp.max_mm / peak)
    assert np.max(np.abs(v @ np.array(warp.weights))) == pytest.approx(0.8 * warp.max_mm)
    lim.check(v, 500.0)
    with pytest.raises(LimitError, match="warp"):
        lim.check(u, 500.0)
    w, one = multiaxis.within_differential(v, lim)
    assert one == 1.0 and w is not None and np.array_equal(w, v)
