"""The calibrated hydraulic rig against the paper's real-rig figures (issue 13).

hil/plants/default.ini (an MTS 850-class rig, build/rigsim's hydraulic
actuator, the default rig) and damper.ini (the same rig with the damper specimen)
are played with the paper's procedure frozen in tests/host/paperproc.py (its
ARX model from the multisine played on each plant, 3 model iterations with the
stable inverse at 1e-4, gamma 1, no Q filter, one play). The references are
ilcrig.signals.reference_set(rate_hz=1000, duration_s=20, seed=0) at
paperproc.RMS_MM, frozen there (an 850-class rig's capacity;
docs/calibration.md).

Asserted (the issue's calibration bounds):

- uncorrected fits within +-3 points of the paper's 33.95 / 72.99 / 94.65 %;
- the paper's corrected fits within 85-97 %, ordered pink < multisine < road;
- pink with the damper no better than without;
- within the rig's capacity: peak load pressure <= 0.9 of supply minus return
  and the spool within its limit in the paper's corrected play and in
  ilcrig's converged (best) drive;
- ilcrig with its own defaults (workflow.fit_model on the built-in
  identification multisine at the multisine's level, workflow.run_correction
  with the rig as the plant) beats the paper on each of the four cases:
  rig 0 >= the paper's corrected fit, and by rig 3 (the best of rig 0 .. rig 3,
  the drive ilcrig delivers) >= 99.5 %.

The +-3 bounds of the corrected row are the issue's "if a plausible set
allows it": docs/calibration.md gives the measured gap; they are printed,
not asserted. The table goes to the test log.
"""

from __future__ import annotations

from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import paperproc
import pytest
import rigfamily as rf
from conftest import require_rigsim
from ilcrig import paper, workflow

ROOT = Path(__file__).resolve().parents[2]
PLANTS = ROOT / "hil" / "plants"
RATE_HZ = paperproc.RATE_HZ

#: case -> (plant file, reference)
CASES = {
    "multisine": ("default.ini", "multisine"),
    "pink": ("default.ini", "pink"),
    "road": ("default.ini", "road"),
    "pink, damper": ("damper.ini", "pink"),
}


@pytest.fixture(scope="module")
def table(tmp_path_factory):
    require_rigsim()
    refs = paperproc.references()
    u_id = workflow.identification_stimulus(RATE_HZ, 20.0)[0]  # ilcrig's own default
    texts = {name: (PLANTS / name).read_text() for name, _ in CASES.values()}

    def player(name):
        tmp = tmp_path_factory.mktemp(name.replace(".", "-"))
        return lambda drive: rf.play(drive, texts[name], tmp)

    def models(name):  # the paper's, from its multisine; ilcrig's, from its own stimulus
        plant = player(name)
        return paperproc.identify(refs["multisine"], plant), workflow.fit_model(
            u_id, plant(u_id), RATE_HZ)

    def run(case):
        name, key = CASES[case]
        plant, r = player(name), refs[key]
        paper_model, ours = fitted[name]
        unc, cor, u = paperproc.fits(r, paper_model, plant)
        res = workflow.run_correction(r, ours, plant, iterations=3)
        rig = [p.fit for p in res.rig_plays.records]
        tmp = tmp_path_factory.mktemp("cap")
        peaks = [paperproc.played_peaks(texts[name], d, tmp) for d in (u, res.drive)]
        return unc, cor, tuple(max(v) for v in zip(*peaks, strict=True)), rig

    with ThreadPoolExecutor(2) as pool:
        fitted = dict(zip(texts, pool.map(models, texts), strict=True))
        rows = dict(zip(CASES, pool.map(run, CASES), strict=True))
    lines = [f"{'case':13} | {'uncorrected paper/ours':>22} | {'corrected paper/ours':>20} | "
             "p_L  spool | ilcrig rig 0 .. rig 3"]
    for case, (unc, cor, (p, s), rig) in rows.items():
        pu = paper.fit(case, "model", 0)
        pu_s = "-" if pu is None else f"{pu:.2f}"
        lines.append(f"{case:13} | {pu_s:>10} {unc:11.2f} | {paper.fit(case, 'rig', 0):9.2f} "
                     f"{cor:10.2f} | {p:4.2f} {s:5.2f} | " + " ".join(f"{f:7.2f}" for f in rig))
    print("\n" + "\n".join(lines) + "\n(p_L, spool: the larger of the paper's corrected "
          "play and ilcrig's best drive, played; of supply - return and of the spool limit)")
    return rows


@pytest.mark.parametrize("case", ["multisine", "pink", "road"])
def test_uncorrected_within_3_points_of_the_paper(table, case):
    unc = table[case][0]
    assert abs(unc - paper.fit(case, "model", 0)) <= 3.0, f"{case}: {unc:.2f} %"


def test_the_paper_correction_lands_where_the_paper_did(table):
    cor = {c: table[c][1] for c in CASES}
    for case, f in cor.items():
        assert 85.0 <= f <= 97.0, f"{case}: corrected {f:.2f} %"
    assert cor["pink"] < cor["multisine"] < cor["road"], cor
    assert cor["pink, damper"] <= cor["pink"], cor


def test_corrected_plays_within_the_rig_capacity(table):
    # p, s: the larger of the paper's corrected play and ilcrig's best drive
    for case, (_, _, (p, s), _) in table.items():
        assert p <= 0.9, f"{case}: peak load pressure {p:.3f} of supply - return"
        assert s <= 1.0, f"{case}: peak spool {s:.3f} of its limit"


@pytest.mark.parametrize("case", list(CASES))
def test_ilcrig_rig_0_at_least_the_paper(table, case):
    _, cor, _, rig = table[case]
    assert rig[0] >= cor, f"{case}: rig 0 {rig[0]:.2f} % < the paper's {cor:.2f} %"


@pytest.mark.parametrize("case", list(CASES))
def test_ilcrig_by_rig_3_at_least_99_5(table, case):
    rig = table[case][3]
    assert max(rig[:4]) >= 99.5, f"{case}: best of rig 0 .. rig 3 {max(rig[:4]):.2f} %"
