"""Every public function validates its arguments and raises ilcrig's own errors.

A table of bad calls, at least one for every function and validating class in
the ``__all__`` of the library modules: each must raise an
:class:`~ilcrig.errors.IlcrigError` (InputError is also a ValueError,
InputTypeError also a TypeError), never a bare built-in or numpy error. Then
the cases of the issue one by one: NaN and complex input, ``nk=1.5``,
``nk=2.0``, malformed model dicts, a tiny reference for ``metrics.fit``.
"""

from __future__ import annotations

import inspect

import numpy as np
import pytest

from ilcrig import (
    arx, band, criteria, estimate, frf, ilc, inverse, io, limits, metrics, mimo, multiaxis, report,
    roads, signals, workflow,
)
from ilcrig.errors import DataFileError, IlcrigError, InputError, InputTypeError

MODULES = (arx, ilc, metrics, signals, limits, inverse, frf, io, workflow, report, band, estimate,
           criteria, mimo, roads, multiaxis)
#: Result records the library builds itself; they hold what they are given.
RECORDS = {"ilc.ConvergenceCheck", "ilc.IlcResult", "workflow.PlayRecord", "workflow.Correction",
           "workflow.Recorder", "report.Section", "criteria.Criteria", "mimo.MimoResult",
           "multiaxis.MultiPlay", "multiaxis.MultiCorrection"}

M = arx.ArxModel(a=[1.0, -0.5], b=[0.5], nk=1)
U = np.sin(np.arange(2000) / 7.0)
Y = M.simulate(U)
C = 1j * np.ones(100)
MU = mimo.orthogonal_multisines(2, 1000.0, 0.5, 3, band_hz=(2.0, 100.0), seed=1).reshape(-1, 2)
MY = np.column_stack([np.convolve(MU[:, 0], [0.0, 0.6, 0.2])[: len(MU)] + 0.1 * MU[:, 1],
                      np.convolve(MU[:, 1], [0.0, 0.5])[: len(MU)]])
MM = mimo.identify(mimo.multisine_frf(MU, MY, 1000.0, 500))
MR = MY[:1000]


def ok_plant(u):
    return M.simulate(u)


BAD = [
    ("arx.ArxModel", lambda: arx.ArxModel(a=[1, 0.5j], b=[1], nk=0), InputError, "a must be real"),
    ("arx.ArxModel", lambda: arx.ArxModel(a=[1], b=[1], nk=1.5), InputError, "nk must be an integer"),
    ("arx.ArxModel", lambda: arx.ArxModel(a=[1], b=["x"], nk=0), InputTypeError, "b must be"),
    ("arx.ArxModel", lambda: arx.ArxModel(a=[1], b=[1], nk=0, rate_hz=np.nan), InputError, "rate_hz must be finite"),
    ("arx.ArxModel", lambda: arx.ArxModel(a=[1], b=[1], nk=0, trusted_hz=(5,)), InputError, "trusted_hz"),
    ("arx.ArxModel.from_dict", lambda: arx.ArxModel.from_dict({"a": [1], "b": [1], "nk": 0, "rate_hz": 1e3, "trusted_hz": [1]}), InputError, "trusted_hz"),
    ("arx.ArxModel.from_dict", lambda: arx.ArxModel.from_dict({"a": [1], "b": [1], "nk": 0, "rate_hz": 1e3, "validation_fit": [1]}), InputTypeError, "validation_fit"),
    ("arx.ArxModel.from_dict", lambda: arx.ArxModel.from_dict([1, 2]), InputTypeError, "mapping"),
    ("arx.ArxModel.from_dict", lambda: arx.ArxModel.from_dict({"a": [1], "b": [1], "nk": 0}), InputError, "lacks key 'rate_hz'"),
    ("arx.ArxModel.simulate", lambda: M.simulate(C), InputError, "u must be real"),
    ("arx.ArxModel.simulate", lambda: M.simulate([0.0, np.nan]), InputError, "not finite at sample 1"),
    ("arx.ArxModel.frequency_response", lambda: M.frequency_response("10 Hz"), InputTypeError, "f_hz"),
    ("arx.fit", lambda: arx.fit(U, Y, 1, 1, 1.5), InputError, "nk must be an integer, got 1.5"),
    ("arx.fit", lambda: arx.fit(U + 0j, Y, 1, 1, 1), InputError, "u must be real"),
    ("arx.fit", lambda: arx.fit(U, Y, 1, 1, 1, rate_hz="1000"), InputTypeError, "rate_hz must be a number"),
    ("arx.fit", lambda: arx.fit(U, Y[:-1], 1, 1, 1), InputError, "differ in length"),
    ("arx.fit_multi", lambda: arx.fit_multi([U], 1, 1, 1), InputError, r"\(u, y\) pair"),
    ("arx.fit_multi", lambda: arx.fit_multi("uy", 1, 1, 1), InputError, "sequence"),
    ("arx.estimate_delay", lambda: arx.estimate_delay(U, Y, max_lag=2.5), InputError, "max_lag"),
    ("arx.identify", lambda: arx.identify(U, Y, nk=1.5), InputError, "nk must be an integer, got 1.5"),
    ("arx.identify", lambda: arx.identify(U, Y, nk=range(3, 0)), InputError, "range"),
    ("arx.identify", lambda: arx.identify(U, Y, validation_fraction=np.nan), InputError, "validation_fraction"),
    ("ilc.default_settings", lambda: ilc.default_settings({"a": [1]}), InputTypeError, "ArxModel"),
    ("ilc.convergence_check", lambda: ilc.convergence_check(M, gain="1", q_cutoff_hz=None), InputTypeError, "gain"),
    ("ilc.convergence_check", lambda: ilc.convergence_check(M, gain=1.0, q_cutoff_hz=None, n_freq=1), InputError, "n_freq"),
    ("ilc.iterate", lambda: ilc.iterate(U, ok_plant, M, iterations=-1), InputError, "iterations"),
    ("ilc.iterate", lambda: ilc.iterate(U, ok_plant, M, iterations=1.5), InputError, "iterations must be an integer"),
    ("ilc.iterate", lambda: ilc.iterate(U, ok_plant, M, target_fit=150), InputError, "target_fit"),
    ("ilc.iterate", lambda: ilc.iterate(U, ok_plant, M, gain=np.nan), InputError, "gain must be finite"),
    ("ilc.iterate", lambda: ilc.iterate(U + 1j, ok_plant, M), InputError, "reference must be real"),
    ("ilc.iterate", lambda: ilc.iterate(U, "plant", M), InputTypeError, "plant must be callable"),
    ("ilc.iterate", lambda: ilc.iterate(U, ok_plant, M, limits=(1, 2, 3)), InputTypeError, "limits"),
    ("ilc.iterate", lambda: ilc.iterate(U[:20], ok_plant, M), InputError, "need at least 30"),
    ("ilc.iterate", lambda: ilc.iterate(U, ok_plant, M, model_update="yes"), InputTypeError, "model_update"),
    ("metrics.fit", lambda: metrics.fit(U, np.zeros_like(U)), InputError, "identically zero"),
    ("metrics.fit", lambda: metrics.fit(U + 1j, U), InputError, "x must be real"),
    ("metrics.nrmse_fit", lambda: metrics.nrmse_fit(U, np.ones_like(U)), InputError, "constant"),
    ("metrics.rms_error", lambda: metrics.rms_error(U, U[:5]), InputError, "differ in length"),
    ("metrics.peak_error", lambda: metrics.peak_error([[1.0]], [[1.0]]), InputError, "1-D"),
    ("metrics.error_psd", lambda: metrics.error_psd(U, U, 1000.0, nperseg=0.5), InputError, "nperseg"),
    ("signals.taper", lambda: signals.taper(U, 1000.0, np.nan), InputError, "taper_s must be finite"),
    ("signals.scale", lambda: signals.scale(U, rms_mm=1j), InputError, "rms_mm must be a real number"),
    ("signals.multisine_lines", lambda: signals.multisine_lines(1000.0, 1.0, (1.0,)), InputTypeError, "band_hz"),
    ("signals.multisine", lambda: signals.multisine(1000.0, 1.0, seed=-1), InputError, "seed"),
    ("signals.multisine", lambda: signals.multisine(1000.0, 1e9), InputError, "at most 10000000"),
    ("signals.multisine", lambda: signals.multisine(1000.0, 1.0, phases="flat"), InputError, "phases"),
    ("signals.multisine_realisations", lambda: signals.multisine_realisations(1000.0, 1.0, 2, 2.0), InputError, "realisations"),
    ("signals.pink_noise", lambda: signals.pink_noise(1000.0, 1.0, seed=1.5), InputError, "seed"),
    ("signals.road_profile", lambda: signals.road_profile(1000.0, 1.0, road_class=3), InputError, "road_class"),
    ("signals.road_profile", lambda: signals.road_profile(1000.0, 1.0, filter_order=0), InputError, "filter_order"),
    ("signals.reference_set", lambda: signals.reference_set(duration_s=-1), InputError, "duration_s must be > 0"),
    ("limits.Limits", lambda: limits.Limits(stroke_mm="250"), InputTypeError, "stroke_mm"),
    ("limits.Limits.check", lambda: limits.Limits().check(U, 1000.0, motion=U[:3]), InputError, "differ in length"),
    ("inverse.q_filter_response", lambda: inverse.q_filter_response([1.0], 10.0, order=2.5), InputError, "order"),
    ("inverse.zero_phase_filter", lambda: inverse.zero_phase_filter(U, "1000", 10.0), InputTypeError, "rate_hz"),
    ("inverse.StableInverse", lambda: inverse.StableInverse("model"), InputTypeError, "ArxModel"),
    ("inverse.StableInverse", lambda: inverse.StableInverse(M, rel_reg=np.inf), InputError, "rel_reg"),
    ("inverse.StableInverse.apply", lambda: inverse.StableInverse(M).apply(U, order=0), InputError, "order"),
    ("inverse.StableInverse.frequency_response", lambda: inverse.StableInverse(M).frequency_response([1j]), InputError, "f_hz must be real"),
    ("frf.FrfEstimate", lambda: frf.FrfEstimate(np.zeros(3), np.zeros((2, 1, 1), complex), np.zeros((2, 1)), "h1", 1e3), InputError, "H must be"),
    ("frf.h1", lambda: frf.h1(U + 1j, U, 1000.0), InputError, "u must be real"),
    ("frf.h2", lambda: frf.h2(U, U, 1000.0, overlap="half"), IlcrigError, "overlap"),
    ("frf.multisine_frf", lambda: frf.multisine_frf(U, U, 1000.0, 1.5), InputError, "period_samples"),
    ("frf.robust_bla", lambda: frf.robust_bla([(U, U)], 1000.0, 100), InputError, "at least 2"),
    ("io.Channel", lambda: io.Channel(np.ones(3) + 1j, 1000.0), InputError, "real"),
    ("io.Channel", lambda: io.Channel(np.ones(3), -1.0), InputError, "rate_hz"),
    ("io.check_rate", lambda: io.check_rate("x.csv", io.Channel(np.ones(3), 1e3), np.nan), InputError, "rate_hz"),
    ("io.read_channels", lambda: io.read_channels(None), InputTypeError, "path"),
    ("io.read_signal", lambda: io.read_signal("x.csv", signal=True), InputTypeError, "signal"),
    ("io.read_signal", lambda: io.read_signal("x.csv", unit="N"), InputError, "unit"),
    ("io.read_signals", lambda: io.read_signals("x.csv", "a"), InputTypeError, "signals must be a sequence"),
    ("io.read_signals", lambda: io.read_signals("x.csv", unit="N"), InputError, "unit"),
    ("io.read_json", lambda: io.read_json(3), InputTypeError, "path"),
    ("io.read_model", lambda: io.read_model("does-not-exist.json"), DataFileError, "no such file"),
    ("io.read_rpc_header", lambda: io.read_rpc_header(b"x.rsp"), InputTypeError, "path"),
    ("io.write_channels", lambda: io.write_channels("x.csv", [1, 2]), InputTypeError, "Channel"),
    ("io.write_channels", lambda: io.write_channels("x.csv", [io.Channel(np.ones(3), 1e3, "a,b")]), DataFileError, "cannot be written"),
    ("io.write_signal", lambda: io.write_signal("x.csv", np.ones(3) + 1j, 1e3), DataFileError, "real"),
    ("io.write_signal", lambda: io.write_signal("x.csv", [1.0, 2.0], 1e3, data_type="DOUBLE"), InputError, "data_type"),
    ("io.write_json", lambda: io.write_json("x.json", {"a": float("nan")}), InputError, "cannot write as JSON"),
    ("workflow.stimulus", lambda: workflow.stimulus("sine", rate_hz=1e3, duration_s=1.0), InputError, "kind"),
    ("workflow.identification_stimulus", lambda: workflow.identification_stimulus(np.nan), InputError, "rate_hz"),
    ("workflow.fit_model", lambda: workflow.fit_model(U[:100], Y[:100], 1000.0), InputError, "need at least 300"),
    ("workflow.fit_model", lambda: workflow.fit_model(U, Y, 1000.0, max_delay=41), InputError, "max_delay"),
    ("workflow.describe", lambda: workflow.describe("model"), InputTypeError, "ArxModel"),
    ("workflow.model_record", lambda: workflow.model_record(M, "multisine"), InputTypeError, "stimulus_desc"),
    ("workflow.rig_limits", lambda: workflow.rig_limits(object()), InputTypeError, "read_param"),
    ("workflow.run_correction", lambda: workflow.run_correction(U, M, model_iterations=-2), InputError, "model_iterations"),
    ("workflow.run_correction", lambda: workflow.run_correction(U, M, rig=3), InputTypeError, "rig"),
    ("report.staged_directory", lambda: report.staged_directory(".", kind="box").__enter__(), InputError, "kind"),
    ("report.write_report", lambda: report.write_report("r", ["pink"], title="t"), InputTypeError, "Section"),
    ("ilc.Corrector", lambda: ilc.Corrector(U + 0j, M), InputError, "reference must be real"),
    ("ilc.Corrector", lambda: ilc.Corrector(U, "model"), InputTypeError, "ArxModel"),
    ("ilc.Corrector", lambda: ilc.Corrector(U, M, band=(1, 2)), InputTypeError, "Band"),
    ("ilc.Corrector.record", lambda: ilc.Corrector(U, M).record(U, U, level=1.5), InputError, "level"),
    ("workflow.describe_band", lambda: workflow.describe_band(None), InputTypeError, "ArxModel"),
    ("workflow.frf_record", lambda: workflow.frf_record(U[:100], Y[:100], 1000.0), InputError, "at least 256"),
    ("band.Band", lambda: band.Band(5.0, 2.0), InputError, "lo_hz < hi_hz"),
    ("band.Band", lambda: band.Band("1", 2.0), InputTypeError, "lo_hz"),
    ("band.trusted_band", lambda: band.trusted_band(U, Y, "model", 1000.0), InputTypeError, "frequency_response"),
    ("band.identification_frf", lambda: band.identification_frf(U, Y[:-1], 1000.0), InputError, "differ in length"),
    ("estimate.PlantEstimate", lambda: estimate.PlantEstimate({"a": 1}), InputTypeError, "ArxModel"),
    ("estimate.PlantEstimate.add_play", lambda: estimate.PlantEstimate(M).add_play(U, Y[:-1]), InputError, "differ in length"),
    ("estimate.model_band", lambda: estimate.model_band("m"), InputTypeError, "ArxModel"),
    ("criteria.evaluate", lambda: criteria.evaluate(U, U[:-1], 1000.0), InputError, "differ in length"),
    ("criteria.third_octave_bands", lambda: criteria.third_octave_bands(10.0, 1.0), InputError, "lo_hz < hi_hz"),
    ("criteria.default_psd_band", lambda: criteria.default_psd_band(np.ones(100), 1000.0), InputError, "constant"),
    ("criteria.psd_deviation_db", lambda: criteria.psd_deviation_db(U, U, 1000.0, (600.0, 700.0)), InputError, "no energy|no 1/3-octave"),
    ("criteria.pseudo_damage", lambda: criteria.pseudo_damage(U, -3), InputError, "m must be"),
    ("frf.partial_coherence", lambda: frf.partial_coherence(np.ones((3, 2)), np.ones((3, 1, 2)), np.ones((3, 1))), InputError, "s_uu must be"),
    ("mimo.orthogonal_multisines", lambda: mimo.orthogonal_multisines(2, 1000.0, 1.0, 2), InputError, "periods"),
    ("mimo.orthogonal_multisines", lambda: mimo.orthogonal_multisines(2.5, 1000.0, 1.0, 3), InputError, "n_inputs"),
    ("mimo.multisine_frf", lambda: mimo.multisine_frf(MU, MY[:-1], 1000.0, 500), InputError, "differ in length"),
    ("mimo.multisine_frf", lambda: mimo.multisine_frf(MU, MY, 1000.0, 500, experiments=3), InputError, "multiple of n_u"),
    ("mimo.trusted_bands", lambda: mimo.trusted_bands("frf"), InputTypeError, "FrfEstimate"),
    ("mimo.identify", lambda: mimo.identify(MM), InputTypeError, "FrfEstimate"),
    ("mimo.coupling", lambda: mimo.coupling(None), InputTypeError, "MimoModel"),
    ("mimo.channel_fits", lambda: mimo.channel_fits(MR, MR[:, :1]), InputError, "differ in shape"),
    ("mimo.MimoModel", lambda: mimo.MimoModel(MM.f_hz, MM.H[:-1], MM.coherence, MM.bands, 1000.0), InputError, "H must be"),
    ("mimo.MimoModel.from_dict", lambda: mimo.MimoModel.from_dict({"rate_hz": 1000.0}), InputError, "lacks key"),
    ("mimo.MimoModel.frequency_response", lambda: MM.frequency_response("1 Hz"), InputTypeError, "f_hz"),
    ("mimo.MimoModel.weight", lambda: MM.weight([1j]), InputError, "f_hz must be real"),
    ("mimo.MimoEstimate", lambda: mimo.MimoEstimate(M), InputTypeError, "MimoModel"),
    ("mimo.MimoEstimate.add_play", lambda: mimo.MimoEstimate(MM).add_play(MU[:100], MR[:100, :1]), InputError, "2 channels"),
    ("mimo.MimoEstimate.predict", lambda: mimo.MimoEstimate(MM).predict(MU[:, :1]), InputError, "2 channels"),
    ("mimo.MimoInverse", lambda: mimo.MimoInverse(MM, output_scale=[1.0, -1.0]), InputError, "output_scale"),
    ("mimo.MimoInverse.apply", lambda: mimo.MimoInverse(MM).apply(MR + 1j), InputError, "e must be real"),
    ("mimo.convergence_check", lambda: mimo.convergence_check(MM, gain=0.0), InputError, "gain"),
    ("mimo.convergence_check", lambda: mimo.convergence_check(MM, gain=1.0, plant="rig"), InputTypeError, "check_plant"),
    ("mimo.Differential", lambda: mimo.Differential("warp", (1.0,), 10.0), InputError, "weights"),
    ("mimo.DriveLimits", lambda: mimo.DriveLimits(channels=(1, 2)), InputTypeError, "Limits"),
    ("mimo.DriveLimits.check", lambda: mimo.DriveLimits(differential=(mimo.Differential("roll", (1, -1, 0), 5.0),)).check(MU, 1000.0), InputError, "3 weights"),
    ("mimo.Corrector", lambda: mimo.Corrector(MR[:, :1], MM), InputError, "2 channels"),
    ("mimo.Corrector", lambda: mimo.Corrector(MR, MM, gain=-1.0), InputError, "gain"),
    ("mimo.Corrector.record", lambda: mimo.Corrector(MR, MM).record(MU[:1000], MR, level=2.0), InputError, "level"),
    ("mimo.Corrector.predicted_fits", lambda: mimo.Corrector(MR, MM).predicted_fits(MU[:1000, :1]), InputError, "2 channels"),
    ("mimo.iterate", lambda: mimo.iterate(MR, "rig", MM), InputTypeError, "plant must be callable"),
    ("mimo.iterate", lambda: mimo.iterate(MR, lambda u: u, MM, iterations=-1), InputError, "iterations"),
    ("mimo.iterate", lambda: mimo.iterate(MR, lambda u: u, MM, limits=limits.Limits()), InputTypeError, "DriveLimits"),
    ("multiaxis.find_period", lambda: multiaxis.find_period(MU[:, 0]), InputError, r"drive must be \(n, n_u\)"),
    ("multiaxis.find_period", lambda: multiaxis.find_period(np.random.default_rng(0).normal(size=(3000, 2))), InputError, "is not 2 experiments"),
    ("multiaxis.identification_drives", lambda: multiaxis.identification_drives(2, 1000.0, periods=2), InputError, "periods"),
    ("multiaxis.identify", lambda: multiaxis.identify(MU, MY, 1000.0, method="arx"), InputError, "method"),
    ("multiaxis.identify", lambda: multiaxis.identify(MU, MY, 1000.0, period_s=0.3), InputError, "periods of 0.3 s"),
    ("multiaxis.identify_rig", lambda: multiaxis.identify_rig("rig", 2, 1000.0), InputTypeError, "rig must be callable"),
    ("multiaxis.run_correction", lambda: multiaxis.run_correction(MR, "model"), InputTypeError, "MimoModel"),
    ("multiaxis.run_correction", lambda: multiaxis.run_correction(MR, MM, model_iterations=-1), InputError, "model_iterations"),
    ("multiaxis.run_per_channel", lambda: multiaxis.run_per_channel(MR, MM, "rig"), InputTypeError, "rig must be callable"),
    ("multiaxis.model_record", lambda: multiaxis.model_record("m", {}), InputTypeError, "MimoModel"),
    ("multiaxis.rig_inputs", lambda: multiaxis.rig_inputs(0), InputError, "axes"),
    ("multiaxis.rig_outputs", lambda: multiaxis.rig_outputs(2, "force"), InputError, "measure"),
    ("multiaxis.rig_channels", lambda: multiaxis.rig_channels(["axis3_mm"], 2), InputError, r"'axis3_mm' is not a response channel of a rig of 2 axes"),
    ("multiaxis.rig_channels", lambda: multiaxis.rig_channels(["axis1_kN"], 2), InputError, "not a response channel"),
    ("multiaxis.rig_plant", lambda: multiaxis.rig_plant(object(), ["axis1_mm"]), InputTypeError, r"rig must have axes and play_axes\(\)"),
    ("multiaxis.rig_limits", lambda: multiaxis.rig_limits(object()), InputTypeError, r"rig must have axes and read_param\(\)"),
    ("multiaxis.within_differential", lambda: multiaxis.within_differential(np.zeros((4, 2)), None), InputTypeError, "limits must be a DriveLimits"),
    ("multiaxis.within_differential", lambda: multiaxis.within_differential(np.zeros(4), mimo.DriveLimits()), InputError, "drive must be 2-D"),
    ("io.check_model_rate", lambda: io.check_model_rate("m.json", 1000.0, 500.0), InputError, r"m\.json: model rate 1000 Hz differs from the rig's 500 Hz"),
    ("roads.track_coherence", lambda: roads.track_coherence([1.0], 0.0), InputError, "track_m"),
    ("roads.wheel_tracks", lambda: roads.wheel_tracks(1000.0, 1.0, road_class="Z"), InputError, "road_class"),
    ("roads.wheel_tracks", lambda: roads.wheel_tracks(1000.0, 1.0, wheelbase_m=-1.0), InputError, "wheelbase_m"),
]


def _validating() -> set[str]:
    names = set()
    for mod in MODULES:
        short = mod.__name__.split(".")[-1]
        for name in mod.__all__:
            obj = getattr(mod, name)
            if inspect.isfunction(obj) or inspect.isclass(obj):
                names.add(f"{short}.{name}")
    return names - RECORDS


def test_every_public_function_and_class_has_a_bad_call_in_the_table():
    covered = {name.rsplit(".", 1)[0] if name.count(".") == 2 else name for name, *_ in BAD}
    assert _validating() - covered == set()


@pytest.mark.parametrize("name, call, exc, match", BAD, ids=[f"{b[0]}-{i}" for i, b in enumerate(BAD)])
def test_bad_call_raises_ilcrig_error(tmp_path, monkeypatch, name, call, exc, match):
    monkeypatch.chdir(tmp_path)
    with pytest.raises(exc, match=match) as info:
        call()
    assert isinstance(info.value, IlcrigError)
    if isinstance(info.value, InputTypeError):
        assert isinstance(info.value, TypeError)
    elif isinstance(info.value, InputError):
        assert isinstance(info.value, ValueError)
    assert list(tmp_path.iterdir()) == []  # nothing written


def test_integral_floats_are_integers():
    assert arx.ArxModel(a=[1], b=[1], nk=2.0).nk == 2
    m = arx.fit(U, Y, 1.0, 1.0, 1.0)
    assert (m.na, m.nb, m.nk) == (1, 1, 1)


def test_fit_takes_a_tiny_reference():
    r = 1e-200 * U
    assert metrics.fit(r, r) == 100.0
    assert metrics.fit(0.5 * r, r) == pytest.approx(75.0)
    assert metrics.fit(np.zeros_like(r), r) == pytest.approx(0.0)
    big = 1e200 * U
    assert metrics.fit(0.5 * big, big) == pytest.approx(75.0)
    assert metrics.rms_error(big, 0 * big) == pytest.approx(1e200 * np.sqrt(np.mean(U**2)))
