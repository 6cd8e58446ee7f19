"""The use cases of ilcrig: identify a rig, then correct a drive on the model and on the rig.

A *plant* is any callable ``plant(drive) -> response`` (arrays of shape (n,),
mm, at the model's rate): the model itself (``model.simulate``), a simulator,
or :class:`ilcrig.session.Rig` over CAN. The workflow is the same for all of
them; only the plant differs. Progress of a long play (a rig play over CAN)
goes through a callback the plant holds itself (``Rig.on_progress``), so the
workflow never special-cases the rig.

- :func:`identification_stimulus`, :func:`fit_model`: the built-in multisine
  and ARX with automatic structure;
- :class:`Recorder`: wraps a plant and records every play (drive, response,
  fit, rms error), announcing each play to an observer;
- :func:`run_correction`: M model iterations (the paper), then N rig
  iterations (beyond the paper), as :class:`Correction`;
- :func:`describe`, :func:`model_record`, :func:`rig_limits`: the model's one
  line, model.json's content, and the ILC limits read from a rig.

No printing and no argparse here: :mod:`ilcrig.cli` and :mod:`ilcrig.demo`
both stand on this module.
"""

from __future__ import annotations

import dataclasses
import datetime as _dt
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ilcrig import __version__, _checks, arx, ilc, metrics, signals
from ilcrig import band as band_mod
from ilcrig.arx import ArxModel
from ilcrig.errors import InputTypeError
from ilcrig.estimate import PlantEstimate, model_band
from ilcrig.limits import DEFAULT_LIMITS, Limits

__all__ = [
    "ID_BAND_HZ",
    "ID_RMS_MM",
    "ID_SEED",
    "MAX_DELAY_SAMPLES",
    "Correction",
    "PlayRecord",
    "Recorder",
    "describe",
    "describe_band",
    "fit_model",
    "frf_record",
    "identification_stimulus",
    "model_record",
    "rig_limits",
    "run_correction",
    "stimulus",
]

#: Default identification stimulus: multisine over this band, Hz ...
ID_BAND_HZ = (0.5, 100.0)
#: ... at this rms, mm ...
ID_RMS_MM = signals.STANDARD_RMS_MM["multisine"]
#: ... with these random phases.
ID_SEED = 11
#: Delay search range of identification, samples (0 .. MAX_DELAY_SAMPLES).
MAX_DELAY_SAMPLES = 10
#: Measured and predicted fit further apart than this (points) are reported.
PREDICTION_TOLERANCE = 2.0
#: Default rms of each stimulus kind, mm (the reference set's).
DEFAULT_RMS_MM = dict(signals.STANDARD_RMS_MM)

Plant = Callable[[NDArray[np.float64]], ArrayLike]


class _ParamReader(Protocol):
    def read_param(self, name: str, *, axis: int = ...) -> float: ...


def stimulus(
    kind: str,
    *,
    rate_hz: float,
    duration_s: float,
    band_hz: tuple[float, float] = (0.5, 100.0),
    rms_mm: float | None = None,
    road_class: str = "C",
    speed_kmh: float = 60.0,
    seed: int = 0,
    taper_s: float = 0.5,
) -> tuple[NDArray[np.float64], dict[str, Any]]:
    """Generate a stimulus with :mod:`ilcrig.signals`; return it and its description.

    Parameters
    ----------
    kind : {"multisine", "pink", "road"}
        The generator.
    rate_hz : float
        Sample rate, Hz.
    duration_s : float
        Length, s.
    band_hz : (float, float), optional
        Band, Hz (for the road: high-pass and low-pass corners).
    rms_mm : float, optional
        Rms, mm. Default: :data:`DEFAULT_RMS_MM` of `kind`.
    road_class : str, optional
        ISO 8608 class A..H (road).
    speed_kmh : float, optional
        Vehicle speed, km/h (road).
    seed : int, optional
        Seed of the random phases or noise.
    taper_s : float, optional
        Raised-cosine ramp in and out, s.

    Returns
    -------
    x : ndarray, shape (n,)
        The stimulus, mm.
    desc : dict
        JSON-ready description (kind, rate, duration, band, rms, seed, ...).
    """
    kind = _checks.one_of(kind, "kind", tuple(DEFAULT_RMS_MM))
    rms = rms_mm if rms_mm is not None else DEFAULT_RMS_MM[kind]
    if kind == "multisine":
        x = signals.multisine(
            rate_hz, duration_s, band_hz=band_hz, rms_mm=rms, taper_s=taper_s, seed=seed
        )
    elif kind == "pink":
        x = signals.pink_noise(
            rate_hz, duration_s, band_hz=band_hz, rms_mm=rms, taper_s=taper_s, seed=seed
        )
    else:
        x = signals.road_profile(
            rate_hz,
            duration_s,
            road_class=road_class,
            speed_kmh=speed_kmh,
            highpass_hz=band_hz[0],
            lowpass_hz=band_hz[1],
            rms_mm=rms,
            taper_s=taper_s,
            seed=seed,
        )
    desc: dict[str, Any] = {
        "kind": kind,
        "rate_hz": rate_hz,
        "duration_s": duration_s,
        "band_hz": list(band_hz),
        "rms_mm": rms,
        "seed": seed,
        "taper_s": taper_s,
    }
    if kind == "road":
        desc.update(road_class=road_class, speed_kmh=speed_kmh)
    return x, desc


def identification_stimulus(
    rate_hz: float, duration_s: float = 20.0
) -> tuple[NDArray[np.float64], dict[str, Any]]:
    """The built-in identification stimulus: multisine 0.5-100 Hz, 1 mm rms.

    Parameters
    ----------
    rate_hz : float
        Sample rate, Hz.
    duration_s : float, optional
        Length, s.

    Returns
    -------
    x : ndarray, shape (n,)
        mm.
    desc : dict
        Its description (see :func:`stimulus`).
    """
    return stimulus(
        "multisine",
        rate_hz=rate_hz,
        duration_s=duration_s,
        band_hz=ID_BAND_HZ,
        rms_mm=ID_RMS_MM,
        seed=ID_SEED,
    )


def fit_model(
    u: ArrayLike, y: ArrayLike, rate_hz: float, max_delay: int = MAX_DELAY_SAMPLES
) -> ArxModel:
    """ARX with automatic structure, the delay searched over 0 .. `max_delay`.

    Every nk in 0 .. `max_delay` is judged on validation data, with the
    orders, instead of ``arx.identify``'s default (the ``estimate_delay``
    ARX(4, 4, nk) scan, then +-1 around it): the delays a position loop can
    have are few, their full search costs about twice the default, and no
    delay estimate can mislead it.

    Parameters
    ----------
    u, y : array_like, shape (n,)
        Drive and measured response, mm.
    rate_hz : float
        Sample rate, Hz.
    max_delay : int, optional
        Largest input delay searched, samples, 0 .. 40.

    Returns
    -------
    ArxModel

    Raises
    ------
    InputError
        A bad argument, or a record shorter than ``10 * (10 + 10 +
        max_delay)`` samples (the largest model searched, see
        :func:`ilcrig._checks.min_record`).
    """
    max_delay = _checks.max_delay(max_delay)
    # the largest candidate: arx.identify's default max_na = max_nb = 10
    _checks.record_length(int(np.size(u)), 10, 10, max_delay, "the identification record")
    return arx.identify(u, y, rate_hz=rate_hz, nk=range(max_delay + 1))


def _model(model: object) -> None:
    if not isinstance(model, ArxModel):
        raise InputTypeError(f"model must be an ArxModel, got {type(model).__name__}")


def describe(model: ArxModel) -> str:
    """One line describing a model: structure, rate, validation fit.

    Parameters
    ----------
    model : ArxModel

    Returns
    -------
    str
    """
    _model(model)
    vf = "n/a" if model.validation_fit is None else f"{model.validation_fit:.3f} %"
    return (
        f"ARX na={model.na} nb={model.nb} nk={model.nk} at {model.rate_hz:g} Hz, "
        f"validation fit {vf}"
    )


def describe_band(model: ArxModel) -> str:
    """One line: the model's trusted band and why each edge lies where it does.

    Parameters
    ----------
    model : ArxModel

    Returns
    -------
    str
    """
    _model(model)
    return model_band(model).describe()


def frf_record(u: ArrayLike, y: ArrayLike, rate_hz: float) -> dict[str, list[float]]:
    """The identification's measured FRF for model.json (the report plots it).

    Parameters
    ----------
    u, y : array_like, shape (n,)
        The identification drive and response, mm.
    rate_hz : float
        Hz.

    Returns
    -------
    dict
        ``f_hz``, ``h_re``, ``h_im``, ``coherence`` (lists, 6 significant digits).
    """
    est = band_mod.identification_frf(u, y, rate_hz)
    h = est.siso()

    def r6(x: NDArray[np.float64]) -> list[float]:
        return [float(f"{v:.6g}") for v in np.nan_to_num(x)]

    return {
        "f_hz": r6(est.f_hz),
        "h_re": r6(h.real),
        "h_im": r6(h.imag),
        "coherence": r6(est.coherence[:, 0]),
    }


def model_record(
    model: ArxModel, stimulus_desc: dict[str, Any], frf: dict[str, list[float]] | None = None
) -> dict[str, Any]:
    """model.json content: the model's own dict plus stimulus, FRF and creation time.

    Parameters
    ----------
    model : ArxModel
    stimulus_desc : dict
        How the identification data were made (see :func:`stimulus`).
    frf : dict, optional
        :func:`frf_record` of the identification data.

    Returns
    -------
    dict
    """
    _model(model)
    if not isinstance(stimulus_desc, dict):
        raise InputTypeError(f"stimulus_desc must be a dict, got {type(stimulus_desc).__name__}")
    d = model.to_dict()
    d["stimulus"] = stimulus_desc
    if frf is not None:
        d["frf"] = frf
    d["created"] = _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds")
    d["ilcrig_version"] = __version__
    return d


def rig_limits(rig: _ParamReader, axis: int = 1) -> Limits:
    """The ILC drive limits from a target's software stroke and velocity limits.

    Parameters
    ----------
    rig : object with ``read_param(name) -> float``
        e.g. :class:`ilcrig.session.Rig`.
    axis : int, optional
        The axis whose limits (per-axis parameters, protocol 3), default 1;
        another than 1 needs ``read_param(name, axis=axis)``.

    Returns
    -------
    Limits
    """
    if not callable(getattr(rig, "read_param", None)):
        raise InputTypeError(f"rig must have read_param(name), got {type(rig).__name__}")
    kw = {} if axis == 1 else {"axis": axis}
    return Limits(
        stroke_mm=rig.read_param("LIMIT_STROKE", **kw),
        velocity_mm_s=rig.read_param("LIMIT_VELOCITY", **kw),
        acceleration_mm_s2=DEFAULT_LIMITS.acceleration_mm_s2,
    )


@dataclass(frozen=True)
class PlayRecord:
    """One drive played: on the model or on the rig.

    Attributes
    ----------
    source : str
        ``"model"`` or ``"rig"``.
    index : int
        Update count within `source` (0 = first play of that source).
    drive, response : ndarray, shape (n,)
        mm.
    fit : float or None
        Eq. 9 fit of `response` to the reference, %; None without one.
    rms_error_mm : float or None
        Rms of ``response - reference``, mm.
    predicted_fit : float or None
        The fit the plant estimate predicted for this play before it was
        played, %.
    level : float
        The level the drive was played at (1 but for a reduced first play;
        `drive` is as played).
    """

    source: str
    index: int
    drive: NDArray[np.float64]
    response: NDArray[np.float64]
    fit: float | None
    rms_error_mm: float | None
    predicted_fit: float | None = None
    level: float = 1.0

    @property
    def disagrees(self) -> bool:
        """The measured fit differs from the predicted one by more than 2 points."""
        return (
            self.fit is not None
            and self.predicted_fit is not None
            and abs(self.fit - self.predicted_fit) > PREDICTION_TOLERANCE
        )


@dataclass
class Recorder:
    """Wraps a plant callable and records every play.

    Parameters
    ----------
    plant : callable
        ``plant(drive) -> response``, mm, shape (n,).
    reference : ndarray, shape (n,) or None
        For the fit; None for identification plays.
    source : str
        ``"model"`` or ``"rig"`` (the table's source column).
    label : str, optional
        The reference's name, for observers.
    before_play : callable, optional
        Called as ``before_play(label, source, index)`` before each play
        (e.g. to label a progress bar).
    after_play : callable, optional
        Called with the :class:`PlayRecord` after each play (e.g. to print
        its row); with :meth:`annotate`, once the prediction is known.
    records : list of PlayRecord, optional
        The plays so far.
    """

    plant: Plant
    reference: NDArray[np.float64] | None
    source: str
    label: str = ""
    before_play: Callable[[str, str, int], Any] | None = None
    after_play: Callable[[PlayRecord], Any] | None = None
    records: list[PlayRecord] = field(default_factory=list)
    announce_later: bool = False

    def __call__(self, drive: NDArray[np.float64]) -> NDArray[np.float64]:
        """Play `drive` on the plant, record it, and return the response.

        Parameters
        ----------
        drive : ndarray, shape (n,)
            mm.

        Returns
        -------
        ndarray, shape (n,)
            The plant's response, mm.
        """
        i = len(self.records)
        if self.before_play is not None:
            self.before_play(self.label, self.source, i)
        y = np.asarray(self.plant(drive), dtype=np.float64)
        ref = self.reference
        rec = PlayRecord(
            self.source,
            i,
            np.array(drive, dtype=np.float64),
            y,
            None if ref is None else metrics.fit(y, ref),
            None if ref is None else metrics.rms_error(y, ref),
        )
        self.records.append(rec)
        if self.after_play is not None and not self.announce_later:
            self.after_play(rec)
        return y

    def annotate(self, index: int, predicted_fit: float, level: float) -> None:
        """Add the prediction and level of play `index`; then announce it.

        Parameters
        ----------
        index : int
            The play.
        predicted_fit : float
            The fit the estimate predicted for it, %.
        level : float
            The level it was played at.
        """
        rec = dataclasses.replace(self.records[index], predicted_fit=predicted_fit, level=level)
        if level != 1.0 and self.reference is not None:
            rec = dataclasses.replace(
                rec,
                fit=metrics.fit(rec.response, level * self.reference),
                rms_error_mm=metrics.rms_error(rec.response, level * self.reference),
            )
        self.records[index] = rec
        if self.after_play is not None:
            self.after_play(rec)

    @property
    def fits(self) -> list[float]:
        """Fit of every play, %."""
        return [r.fit for r in self.records if r.fit is not None]


@dataclass
class Correction:
    """Outcome of :func:`run_correction`.

    Attributes
    ----------
    reference : ndarray, shape (n,)
        mm.
    rate_hz : float
        Hz.
    model : ArxModel
        The model the correction used.
    model_plays : Recorder
        The model iterations.
    rig_plays : Recorder or None
        The rig iterations (None off-line).
    drive : ndarray, shape (n,)
        The result: the best drive played on the rig, or on the model off-line.
    final_fit_rig : float or None
        Fit of `drive` on the rig, %; None off-line.
    """

    reference: NDArray[np.float64]
    rate_hz: float
    model: ArxModel
    model_plays: Recorder
    rig_plays: Recorder | None
    drive: NDArray[np.float64]
    final_fit_rig: float | None

    def plays(self) -> list[PlayRecord]:
        """Every play, model then rig."""
        out = list(self.model_plays.records)
        if self.rig_plays is not None:
            out += self.rig_plays.records
        return out

    @property
    def best_fit(self) -> float:
        """The fit of :attr:`drive`: on the rig, or on the model off-line, %."""
        if self.final_fit_rig is not None:
            return self.final_fit_rig
        return max(self.model_plays.fits)

    def summary(self, reference_name: str) -> dict[str, Any]:
        """summary.json content (see the README's ``correct --summary``).

        Parameters
        ----------
        reference_name : str
            The reference's name (its file's stem).

        Returns
        -------
        dict
        """
        its = [
            {
                "index": p.index,
                "source": p.source,
                "fit": p.fit,
                "predicted_fit": p.predicted_fit,
                "level": p.level,
                "rms_error_mm": p.rms_error_mm,
            }
            for p in self.plays()
        ]
        m = self.model
        return {
            "reference": reference_name,
            "rate_hz": float(self.rate_hz),
            "model": {"na": m.na, "nb": m.nb, "nk": m.nk},
            "iterations": its,
            "final_fit_rig": self.final_fit_rig,
        }


def run_correction(
    reference: ArrayLike,
    model: ArxModel,
    rig: Plant | None = None,
    *,
    label: str = "",
    limits: Limits | None = None,
    model_iterations: int = 3,
    iterations: int = 3,
    target_fit: float | None = None,
    gain: float | None = None,
    first_play_level: float = 1.0,
    before_play: Callable[[str, str, int], Any] | None = None,
    after_play: Callable[[PlayRecord], Any] | None = None,
) -> Correction:
    """Model iterations (the paper), then rig iterations unless `rig` is None.

    On the model the estimate is the model in its band and the position
    loop's DC asymptote below it, and learns nothing (a play of the model
    teaches nothing); on the rig it starts from the same estimate and learns
    from every play (:mod:`ilcrig.estimate`). Every play records the fit the
    estimate predicted for it, rig 0's by the estimate its drive was made on.

    Parameters
    ----------
    reference : array_like, shape (n,)
        mm, at ``model.rate_hz``.
    model : ArxModel
        The identified model.
    rig : callable, optional
        The rig: ``rig(drive) -> response`` (e.g. :class:`ilcrig.session.Rig`);
        None for off-line (model iterations only).
    label : str, optional
        The reference's name, passed to the observers.
    limits : Limits, optional
        Drive limits (e.g. :func:`rig_limits`); default the default rig's.
    model_iterations, iterations : int, optional
        Updates on the model (always all of them) and on the rig (fewer when
        `target_fit` is reached or the fit stops improving).
    target_fit : float, optional
        Stop the rig iterations at this fit, %.
    gain : float, optional
        Learning gain (default from the model).
    first_play_level : float, optional
        Level of the first rig play, 0 < level <= 1 (RPC practice on a new
        specimen: 0.5); the loop goes on at full level.
    before_play, after_play : callable, optional
        Observers of every play (see :class:`Recorder`).

    Returns
    -------
    Correction
    """
    _model(model)
    r = _checks.signal(reference, "reference")
    model_iterations = _checks.iterations(model_iterations, "model_iterations")
    if rig is not None and not callable(rig):
        raise InputTypeError(f"rig must be callable or None, got {type(rig).__name__}")
    # the model iterations iterate on the model in its band and on the position
    # loop's DC asymptote below it (ilcrig.estimate): the rig 0 drive corrects
    # the low band the identification left incoherent, as the rig plays do
    mest = PlantEstimate(model, learn=False, low_asymptote=True)
    mrec = Recorder(mest.simulate, r, "model", label, before_play, after_play, announce_later=True)
    mres = ilc.iterate(
        r,
        mrec,
        model,
        iterations=model_iterations,
        gain=gain,
        limits=limits,
        min_improvement=None,
        model_update=False,
        low_asymptote=True,
        max_change=None,  # no rig is played: the limit is on rig plays
        on_play=lambda k, pred, fit: mrec.annotate(k, pred, 1.0),
    )
    if rig is None:
        return Correction(r, model.rate_hz, model, mrec, None, mres.drive, None)
    rrec = Recorder(rig, r, "rig", label, before_play, after_play, announce_later=True)
    levels = [first_play_level]

    def on_rig_play(k: int, pred: float, fit: float) -> None:
        rrec.annotate(k, pred, levels[0] if k == 0 else 1.0)

    rres = ilc.iterate(
        r,
        rrec,
        model,
        initial_drive=mres.drive,
        iterations=iterations,
        target_fit=target_fit,
        gain=gain,
        limits=limits,
        first_play_level=first_play_level,
        low_asymptote=True,  # rig 0 predicted by the estimate its drive was made on
        on_play=on_rig_play,
    )
    return Correction(
        r, model.rate_hz, model, mrec, rrec, rres.drive, float(rres.history[rres.best_index])
    )
