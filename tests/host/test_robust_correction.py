"""Robust correction on rigs the defaults were never tuned on (build/rigsim as the rig).

A seeded family of 24 mismatched rigs (tests/host/rigfamily.py: position-loop
gain 0.5-10 x, valve 60-200 Hz, oil column 40-300 Hz or rigid, damper or none,
LVDT noise 1-10 um; one in three a hydraulic 850-class rig with flow asymmetry
(single-rod area ratio 0.5-0.9, or double-rod) and seal friction; one in
three drifts from play to play). Each rig identifies its own model from the
built-in multisine (20 s), exactly as ``ilcrig identify`` does, then every
reference is corrected with ilcrig's default settings:
3 model iterations, then rig plays. ``make test`` runs three of the references
(pink noise, the slow road with a pothole, the 0.2-100 Hz multisine) at 10 s;
``bench/robust_family.py`` runs all five at 20 s with 10 rig plays.

On a hydraulic rig the standard amplitudes can be beyond what the rig can do
(at the set's earlier amplitudes pink at 5 mm rms needed ~3.6 m/s): each reference, and the identification
multisine, is scaled by the factor ``rigsim --capacity`` finds it trackable up
to (demanded oil force within 1/1.3 of stall, spool within full command;
:func:`rigfamily.scaled_references`), and the log says by how much.

Asserted, for every rig x reference case:

- the model-corrected drive, played once (``rig 0``), is never more than 0.5
  points below the uncorrected drive on the same plant file;
- on the linear rigs without drift (today's linear keys) it reaches >= 97 %
  wherever the uncorrected drive was below 97 %;
- the median over the cases is >= 99.9 % by ``rig 2`` and every case >= 99.5 %
  by ``rig 3`` (best of rig 0 .. rig 3);
- over 10 rig plays of a rig without drift the fit never drops by more than
  0.1 point from one play to the next (four rigs, one reference each);
- on a drifting rig each new drive, played on the new plant, is at least as
  good as the previous drive replayed on that plant, minus 0.1 point (a
  test-only extra play).

The table (rig, reference, uncorrected, each rig play) goes to the test log.
"""

from __future__ import annotations

import statistics
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np
import pytest
import rigfamily as rf

from conftest import require_rigsim
from ilcrig import ilc, metrics, workflow

RATE_HZ = 1000.0
DURATION_S = 10.0
REFERENCES = ("pink", "slow road", "wide multisine")
N_RIGS = 24


def _case(rig: rf.Rig, model, key: str, r: np.ndarray, tmp: Path, rig_updates: int = 3):
    plays = [0]

    def plant(drive):
        y = rf.play(drive, rig.plant_text(plays[0]), tmp)
        plays[0] += 1
        return y

    uncorrected = metrics.fit(rf.play(r, rig.plant_text(0), tmp), r)
    res = workflow.run_correction(r, model, plant, iterations=rig_updates)
    rig_fits = [p.fit for p in res.rig_plays.records]
    return uncorrected, rig_fits


def _identify(rig: rf.Rig, tmp: Path):
    u = rf.identification_stimulus(rig, tmp, RATE_HZ, 20.0)
    y = rf.play(u, rig.plant_text(0), tmp)
    return workflow.fit_model(u, y, RATE_HZ)


@pytest.fixture(scope="module")
def family(tmp_path_factory):
    require_rigsim()
    rigs = rf.draw(N_RIGS)
    standard = rf.references(RATE_HZ, DURATION_S)

    def run(rig):
        tmp = tmp_path_factory.mktemp(rig.name)
        refs, scale = rf.scaled_references(rig, {k: standard[k] for k in REFERENCES}, tmp)
        model = _identify(rig, tmp)
        rows = []
        for key in REFERENCES:
            unc, fits = _case(rig, model, key, refs[key], tmp)
            rows.append((rig, key, scale[key], unc, fits))
        return model, refs, rows

    with ThreadPoolExecutor(2) as pool:
        out = list(pool.map(run, rigs))
    models = {rig.name: m for rig, (m, _, _) in zip(rigs, out, strict=True)}
    refs = {rig.name: r for rig, (_, r, _) in zip(rigs, out, strict=True)}
    rows = [(rig, key, unc, fits) for _, _, rs in out for rig, key, _, unc, fits in rs]
    lines = [f"{'rig':6} {'reference':15} {'level':>5} {'uncorrected':>11} | rig 0 .. rig 3"]
    for _, _, rs in out:
        for rig, key, k, unc, fits in rs:
            lines.append(f"{rig.name:6} {key:15} {k:5.2f} {unc:11.3f} | "
                         + " ".join(f"{f:8.3f}" for f in fits))
    print("\n" + "\n".join(lines) + "\n(level: the reference's scale, below 1 where a hydraulic "
          "rig's capacity (rigsim --capacity) needs it; the identification multisine is "
          "scaled alike)\n" + "\n".join(f"{r.name}: {r.describe()}" for r in rigs))
    return rigs, refs, models, rows


def _by(fits, k):
    return max(fits[: k + 1])


def test_the_family_is_what_the_issue_asks_for(family):
    rigs, _, _, _ = family
    assert len(rigs) >= 24
    keys = [r.keys for r in rigs]
    kp = [k["controller.kp"] / rf.DEFAULT_KP for k in keys]
    assert min(kp) >= 0.5 and max(kp) <= 10 and max(kp) / min(kp) > 5
    assert all(60 <= k["valve.natural_frequency_hz"] <= 200 for k in keys)
    hyd = [r.keys for r in rigs if r.hydraulic]
    assert len(hyd) == len(rigs) // 3
    assert any(h["actuator.area_ratio"] < 0.6 for h in hyd)
    assert any(h["actuator.area_ratio"] == 1 for h in hyd)
    assert all(h["friction.breakaway_n"] > h["friction.coulomb_n"] > 0 for h in hyd)
    assert any(r.drifts for r in rigs if r.hydraulic)
    assert any(r.keys["oil_column.frequency_hz"] == 0 for r in rigs if not r.hydraulic)
    assert any(k.get("specimen.rebound_n_s_m", 0) > 0 for k in keys)
    assert any(k.get("specimen.rebound_n_s_m", 0) == 0 for k in keys)
    assert all(r.gm_db >= 6 and r.pm_deg >= 45 for r in rigs)
    assert sum(r.drifts for r in rigs) == len(rigs) // 3
    slow = rf.slow_road(RATE_HZ, 20.0)
    spec = np.abs(np.fft.rfft(slow - np.mean(slow))) ** 2
    f = np.fft.rfftfreq(slow.size, 1 / RATE_HZ)
    assert np.sum(spec[(f >= 0.2) & (f <= 2)]) >= 0.8 * np.sum(spec)
    assert np.sqrt(np.mean(slow**2)) == pytest.approx(8.0, rel=0.05)


def test_rig03_is_the_hil_case_and_stays_linear(family):
    # tests/hil/test_cli_correct.py plays rigfamily.draw(4)[3] over vcan
    rig = family[0][3]
    assert rf.draw(4)[3].keys == rig.keys
    assert not rig.hydraulic and not rig.drifts
    assert rig.keys["oil_column.frequency_hz"] == pytest.approx(96, abs=0.5)
    assert rig.keys["specimen.rebound_n_s_m"] > 0
    assert rig.keys["sensor.noise_um_rms"] == pytest.approx(8.9, abs=0.05)


def test_a_hydraulic_rig_plays_its_references_within_its_capacity(family, tmp_path):
    rigs, refs, _, _ = family
    for rig in [r for r in rigs if r.hydraulic]:
        for key, r in refs[rig.name].items():
            cap = rf.capacity(rig.plant_text(0), r, tmp_path)
            # the motion within 1/1.3 of stall (peak load pressure <= 0.77 of
            # supply minus return) and the spool within full command
            assert cap["demanded_force"] <= 1 / 1.3 + 0.01, (rig.name, key, cap)
            assert cap["trackable"] >= 0.99, (rig.name, key, cap)


def test_the_model_corrected_drive_never_makes_a_rig_worse(family):
    _, _, _, rows = family
    for rig, key, unc, fits in rows:
        assert fits[0] >= unc - 0.5, f"{rig.name} {key}: uncorrected {unc:.3f}, rig 0 {fits[0]:.3f}"
        if not rig.drifts and not rig.hydraulic and unc < 97.0:
            assert fits[0] >= 97.0, f"{rig.name} {key}: rig 0 {fits[0]:.3f} < 97 %"


def test_median_by_rig_2_and_every_case_by_rig_3(family):
    _, _, _, rows = family
    by2 = [_by(fits, 2) for _, _, _, fits in rows]
    assert statistics.median(by2) >= 99.9, f"median by rig 2: {statistics.median(by2):.3f}"
    low = [f"{rig.name} {key}: {_by(fits, 3):.3f}" for rig, key, _, fits in rows
           if _by(fits, 3) < 99.5]
    assert not low, "below 99.5 % by rig 3: " + "; ".join(low)


def test_ten_plays_without_drift_never_drop(family, tmp_path):
    rigs, refs, models, _ = family
    steady = [r for r in rigs if not r.drifts][:4]
    for rig, key in zip(steady, ("pink", "slow road", "wide multisine", "pink"), strict=True):
        r = refs[rig.name][key]

        def plant(drive, rig=rig):
            return rf.play(drive, rig.plant_text(0), tmp_path)

        res = workflow.run_correction(r, models[rig.name], None)
        out = ilc.iterate(r, plant, models[rig.name], initial_drive=res.drive, iterations=9,
                          min_improvement=None)
        h = out.history
        assert len(h) == 10
        drops = -np.diff(h)
        print(f"{rig.name} {key}: " + " ".join(f"{f:.3f}" for f in h))
        assert np.max(drops) <= 0.1, f"{rig.name} {key}: {h}"


def test_a_drifting_rig_is_followed(family, tmp_path):
    rigs, refs, models, _ = family
    for rig in [x for x in rigs if x.drifts][:4]:
        r = refs[rig.name]["pink"]
        model = models[rig.name]
        start = workflow.run_correction(r, model, None).drive
        corr = ilc.Corrector(r, model)
        u = start
        for k in range(4):
            y = rf.play(u, rig.plant_text(k), tmp_path)
            corr.record(u, y)
            if k:  # the previous drive replayed on today's plant (test-only play)
                replay = metrics.fit(rf.play(corr.drives[k - 1], rig.plant_text(k), tmp_path), r)
                assert corr.fits[k] >= replay - 0.1, (rig.name, k, corr.fits, replay)
            u = corr.next_drive()
