"""The multi-axis use cases: identify a rig of n_u actuators, then correct a drive.

A *multi-axis plant* is any callable ``plant(drive) -> response`` with drives of
shape (n, n_u), mm, and responses (n, n_y) in the responses' units, at the
model's rate: the reference plant (``ilcrig._fourposter``), a simulator, a
controller reached through files, a rig target of N axes over CAN
(:func:`rig_plant`).

- :func:`identification_drives`: the orthogonal multisines back to back, one
  record (what a controller plays from one drive file), and its description;
- :func:`identify`: the model from such a record and its response
  (:func:`ilcrig.mimo.multisine_frf`), or from random drives (H1);
- :func:`identify_rig`: both, on a plant callable;
- :func:`run_correction`: M model iterations, then N rig iterations (the worst
  channel decides), as :class:`MultiCorrection`;
- :func:`run_per_channel`: the same plays with every channel corrected on its
  own (single-axis correction with the diagonal of the same FRF): what a
  single-axis tool does on a multi-axis rig;
- :func:`model_record`: model.json's content;
- :func:`rig_outputs`, :func:`rig_plant`, :func:`rig_limits`: a rig target of
  N axes over CAN (:meth:`ilcrig.session.Rig.play_axes`) as a multi-axis
  plant, its response channels named ``axis<a>_mm`` (axis a's measured
  position) and ``axis<a>_m/s2`` (its remote sensor), its drives
  ``axis<a>_mm``, and its per-axis drive limits.

No printing and no argparse here: the CLI and the demo both stand on it.
"""

from __future__ import annotations

import datetime as _dt
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ilcrig import __version__, _checks, frf, mimo
from ilcrig.errors import InputError, InputTypeError

__all__ = [
    "ID_BAND_HZ",
    "ID_PERIODS",
    "ID_PERIOD_S",
    "ID_RMS_MM",
    "ID_SEED",
    "ID_SLOPE",
    "RIG_MEASURES",
    "MultiCorrection",
    "MultiPlay",
    "find_period",
    "identification_drives",
    "identify",
    "identify_rig",
    "model_record",
    "rig_channels",
    "rig_inputs",
    "rig_limits",
    "rig_outputs",
    "rig_plant",
    "run_correction",
    "run_per_channel",
    "within_differential",
]

#: Built-in identification: lines over this band, Hz ...
ID_BAND_HZ = (0.5, 80.0)
#: ... every 1 / ID_PERIOD_S Hz ...
ID_PERIOD_S = 10.0
#: ... ID_PERIODS periods per experiment (the first is the transient) ...
ID_PERIODS = 3
#: ... amplitudes falling as f^ID_SLOPE (a flat velocity spectrum, as a road's) ...
ID_SLOPE = -1.0
#: ... at this rms per channel, mm ...
ID_RMS_MM = 6.0
#: ... with these random phases.
ID_SEED = 11

MultiPlant = Callable[[NDArray[np.float64]], ArrayLike]

#: A rig's response channels of each axis: what is measured -> its unit (the
#: column ``axis<a>_<unit>``): the position (RIG_RESPONSE_a), the remote
#: sensor's acceleration (RIG_ACCEL_a).
RIG_MEASURES = {"position": "mm", "accel": "m/s2"}


def identification_drives(
    n_inputs: int,
    rate_hz: float,
    *,
    period_s: float = ID_PERIOD_S,
    periods: int = ID_PERIODS,
    band_hz: tuple[float, float] = ID_BAND_HZ,
    slope: float = ID_SLOPE,
    rms_mm: float = ID_RMS_MM,
    seed: int = ID_SEED,
) -> tuple[NDArray[np.float64], dict[str, Any]]:
    """The n_u orthogonal multisine experiments back to back, and their description.

    Parameters
    ----------
    n_inputs : int
        Drive channels n_u.
    rate_hz : float
        Sample rate, Hz.
    period_s : float, optional
        Period, s.
    periods : int, optional
        Periods per experiment (>= 3).
    band_hz : (float, float), optional
        Band of the lines, Hz.
    slope : float, optional
        Amplitude slope (see :func:`ilcrig.mimo.orthogonal_multisines`).
    rms_mm : float, optional
        Rms per channel, mm.
    seed : int, optional
        Phase seed.

    Returns
    -------
    drive : ndarray, shape (n_u * periods * n_per, n_u)
        mm.
    desc : dict
        JSON-ready: kind, rate, period, periods, experiments, band, slope, rms, seed.
    """
    x = mimo.orthogonal_multisines(
        n_inputs, rate_hz, period_s, periods, band_hz=band_hz, slope=slope, rms_mm=rms_mm, seed=seed
    )
    desc = {
        "kind": "orthogonal_multisine",
        "rate_hz": float(rate_hz),
        "period_s": float(period_s),
        "periods": int(periods),
        "experiments": int(x.shape[0]),
        "band_hz": list(band_hz),
        "slope": float(slope),
        "rms_mm": float(rms_mm),
        "seed": int(seed),
    }
    return x.reshape(-1, x.shape[2]), desc


def _periodic(u: NDArray[np.float64], n_exp: int, n_per: int) -> bool:
    n = u.shape[0]
    if n % (n_exp * n_per) or n // (n_exp * n_per) < 3:
        return False
    blocks = u.reshape(n_exp, -1, n_per, u.shape[1])[:, 1:]
    spread = float(np.max(np.abs(blocks - blocks[:, :1])))
    return spread <= 1e-6 * max(float(np.max(np.abs(u))), 1e-300)


def find_period(drive: ArrayLike, experiments: int | None = None) -> int:
    """The period (samples) of a record of orthogonal multisine experiments.

    The smallest period, of at least 16 samples, in which every experiment (the
    record cut into `experiments` equal parts) repeats itself at least 3 times
    from its second period on.

    Parameters
    ----------
    drive : array_like, shape (n, n_u)
        The drives, mm.
    experiments : int, optional
        Experiments in the record (default n_u).

    Returns
    -------
    int

    Raises
    ------
    InputError
        When there is no such period.
    """
    u = np.asarray(_checks.real_array(drive, "drive"))
    if u.ndim != 2:
        raise InputError(f"drive must be (n, n_u), got shape {u.shape}")
    n_exp = u.shape[1] if experiments is None else _checks.integer(experiments, "experiments", lo=1)
    if u.shape[0] % n_exp:
        raise InputError(f"the drive's {u.shape[0]} samples are not {n_exp} equal experiments")
    per_exp = u.shape[0] // n_exp
    for reps in range(per_exp // 16, 2, -1):  # most repetitions first: the smallest period
        if per_exp % reps == 0 and _periodic(u, n_exp, per_exp // reps):
            return int(per_exp // reps)
    raise InputError(
        f"the drive ({u.shape[0]} samples of {u.shape[1]} channels) is not {n_exp} experiments "
        "of at least 3 periods of a periodic multisine (ilcrig stimulus multisine --axes makes "
        "them); use h1 for random drives"
    )


def identify(
    drive: ArrayLike,
    response: ArrayLike,
    rate_hz: float,
    *,
    period_s: float | None = None,
    method: str = "multisine",
    inputs: Sequence[str] | None = None,
    outputs: Sequence[str] | None = None,
) -> mimo.MimoModel:
    """The multi-axis model of an identification record.

    ``"multisine"``: the record must be n_u experiments of whole periods (at
    least 3 each), each drive channel periodic within every experiment after its
    first period, as :func:`identification_drives` makes them; the period is
    `period_s` or found (:func:`find_period`). ``"h1"``: any drives that are not
    fully correlated (e.g. independent random noise per channel); Welch H1.

    Parameters
    ----------
    drive : array_like, shape (n, n_u)
        The drives played, mm.
    response : array_like, shape (n, n_y)
        The responses measured.
    rate_hz : float
        Sample rate, Hz.
    period_s : float, optional
        The multisine's period, s (default: found from the drive).
    method : {"multisine", "h1"}, optional
        The estimator.
    inputs, outputs : sequence of str, optional
        Channel names.

    Returns
    -------
    ilcrig.mimo.MimoModel
    """
    method = _checks.one_of(method, "method", ("multisine", "h1"))
    u = np.asarray(_checks.real_array(drive, "drive"))
    rate = _checks.positive(rate_hz, "rate_hz")
    if u.ndim != 2:
        raise InputError(f"drive must be (n, n_u), got shape {u.shape}")
    if method == "h1":
        est = frf.h1(u, response, rate)
    else:
        if period_s is None:
            n_per = find_period(u)
        else:
            n_per = _checks.n_samples(rate, period_s, duration_name="period_s")
            if not _periodic(u, u.shape[1], n_per):
                raise InputError(
                    f"the drive ({u.shape[0]} samples of {u.shape[1]} channels) is not "
                    f"{u.shape[1]} experiments of at least 3 periods of {period_s:g} s"
                )
        est = mimo.multisine_frf(u, response, rate, n_per)
    return mimo.identify(est, inputs=inputs, outputs=outputs)


def identify_rig(
    rig: MultiPlant,
    n_inputs: int,
    rate_hz: float,
    *,
    inputs: Sequence[str] | None = None,
    outputs: Sequence[str] | None = None,
    seed: int = ID_SEED,
) -> tuple[mimo.MimoModel, dict[str, Any]]:
    """Play the built-in identification on `rig` and identify it.

    Parameters
    ----------
    rig : callable
        ``rig(drive (n, n_u)) -> response (n, n_y)``.
    n_inputs : int
        n_u.
    rate_hz : float
        Hz.
    inputs, outputs : sequence of str, optional
        Channel names.
    seed : int, optional
        Phase seed.

    Returns
    -------
    model : ilcrig.mimo.MimoModel
    desc : dict
        The stimulus' description.
    """
    if not callable(rig):
        raise InputTypeError(f"rig must be callable, got {type(rig).__name__}")
    u, desc = identification_drives(n_inputs, rate_hz, seed=seed)
    y = rig(u.copy())
    return identify(u, y, rate_hz, inputs=inputs, outputs=outputs), desc


@dataclass(frozen=True)
class MultiPlay:
    """One multi-axis play, on the model or on the rig.

    Attributes
    ----------
    source : str
        ``"model"`` or ``"rig"``.
    index : int
        Updates within the source (0 = its first play).
    drive : ndarray, shape (n, n_u)
        As played, mm.
    response : ndarray, shape (n, n_y)
    fits : ndarray, shape (n_y,)
        Per channel, %.
    predicted : ndarray, shape (n_y,), or None
        The fits the estimate predicted before the play.
    level : float
        Play level.
    """

    source: str
    index: int
    drive: NDArray[np.float64]
    response: NDArray[np.float64]
    fits: NDArray[np.float64]
    predicted: NDArray[np.float64] | None = None
    level: float = 1.0

    @property
    def worst(self) -> float:
        """The worst channel's fit, %."""
        return float(np.min(self.fits))


@dataclass
class MultiCorrection:
    """Outcome of :func:`run_correction` (or :func:`run_per_channel`).

    Attributes
    ----------
    reference : ndarray, shape (n, n_y)
    rate_hz : float
    model : ilcrig.mimo.MimoModel
    plays : list of MultiPlay
        Model plays, then rig plays.
    drive : ndarray, shape (n, n_u)
        The best drive: on the rig, or on the model off-line.
    how : str
        ``"mimo"`` or ``"per-channel"``.
    """

    reference: NDArray[np.float64]
    rate_hz: float
    model: mimo.MimoModel
    plays: list[MultiPlay] = field(default_factory=list)
    drive: NDArray[np.float64] = field(default_factory=lambda: np.zeros((0, 0)))
    how: str = "mimo"

    def fits(self, source: str) -> list[NDArray[np.float64]]:
        """Per-channel fits of every play of `source`.

        Parameters
        ----------
        source : {"model", "rig"}
            Which plays.

        Returns
        -------
        list of ndarray, shape (n_y,)
        """
        return [p.fits for p in self.plays if p.source == source]

    @property
    def final_fits_rig(self) -> NDArray[np.float64] | None:
        """The best rig play's per-channel fits (None off-line)."""
        rig = [p for p in self.plays if p.source == "rig" and p.level == 1.0]
        return None if not rig else max(rig, key=lambda p: p.worst).fits

    def report_sections(
        self, reference_name: str, sources: Sequence[str] = ("model", "rig")
    ) -> list[Any]:
        """One :class:`ilcrig.report.Section` per response channel.

        Each section shows the channel's reference and its response of every
        play of `sources`; the drive shown is drive channel ``min(i, n_u - 1)``
        (the drives are all in the model's description).

        Parameters
        ----------
        reference_name : str
            The reference's name; the sections are ``"<name>: <output>"``.
        sources : sequence of {"model", "rig"}, optional
            Which plays.

        Returns
        -------
        list of ilcrig.report.Section
        """
        from ilcrig import io, report, workflow

        n_u = self.model.n_u
        sections = []
        for i, out in enumerate(self.model.outputs):
            plays = [
                workflow.PlayRecord(
                    p.source,
                    p.index,
                    p.drive[:, min(i, n_u - 1)],
                    p.response[:, i],
                    float(p.fits[i]),
                    float(np.sqrt(np.mean((p.response[:, i] - self.reference[:, i]) ** 2))),
                    None if p.predicted is None else float(p.predicted[i]),
                    p.level,
                )
                for p in self.plays
                if p.source in sources
            ]
            sections.append(
                report.Section(
                    f"{reference_name}: {out}",
                    self.reference[:, i],
                    self.rate_hz,
                    plays,
                    f"{self.how}; {self.model.describe()}",
                    unit=io._split_column(out)[1],
                )
            )
        return sections

    def summary(self, reference_name: str) -> dict[str, Any]:
        """summary.json content: the SISO schema plus per-channel fits.

        Parameters
        ----------
        reference_name : str
            The reference's name.

        Returns
        -------
        dict
            ``fit`` and ``predicted_fit`` are the worst channel's; ``fits``,
            ``predicted_fits`` and ``rms_error`` name every channel.
        """
        names = self.model.outputs
        its = []
        for p in self.plays:
            err = p.response - p.level * self.reference
            its.append(
                {
                    "index": p.index,
                    "source": p.source,
                    "fit": p.worst,
                    "fits": dict(zip(names, map(float, p.fits), strict=True)),
                    "predicted_fit": None if p.predicted is None else float(p.predicted.min()),
                    "predicted_fits": None
                    if p.predicted is None
                    else dict(zip(names, map(float, p.predicted), strict=True)),
                    "level": p.level,
                    "rms_error": dict(
                        zip(names, map(float, np.sqrt(np.mean(err**2, axis=0))), strict=True)
                    ),
                }
            )
        final = self.final_fits_rig
        return {
            "reference": reference_name,
            "rate_hz": float(self.rate_hz),
            "model": {
                "kind": "mimo",
                "inputs": list(self.model.inputs),
                "outputs": list(names),
                "correction": self.how,
            },
            "iterations": its,
            "final_fit_rig": None if final is None else float(final.min()),
            "final_fits_rig": None
            if final is None
            else dict(zip(names, map(float, final), strict=True)),
        }


def _model_sim(model: mimo.MimoModel) -> MultiPlant:
    est = mimo.MimoEstimate(model, learn=False)
    return est.predict


def run_correction(
    reference: ArrayLike,
    model: mimo.MimoModel,
    rig: MultiPlant | None = None,
    *,
    model_iterations: int = 3,
    iterations: int = 3,
    target_fit: float | None = None,
    gain: float | None = None,
    limits: mimo.DriveLimits | None = None,
    after_play: Callable[[MultiPlay], Any] | None = None,
) -> MultiCorrection:
    """Model iterations from a zero drive, then rig iterations unless `rig` is None.

    Parameters
    ----------
    reference : array_like, shape (n, n_y)
        Targets, the model's output units, at ``model.rate_hz``.
    model : ilcrig.mimo.MimoModel
        The identified model.
    rig : callable, optional
        The multi-axis plant; None off-line.
    model_iterations, iterations : int, optional
        Updates on the model (all of them) and on the rig (fewer at `target_fit`
        or when the worst channel stops improving).
    target_fit : float, optional
        Stop the rig iterations when every channel reaches it, %.
    gain : float, optional
        Learning gain (default 1).
    limits : ilcrig.mimo.DriveLimits, optional
        Drive limits (default: the default rig's on every channel).
    after_play : callable, optional
        Called with every :class:`MultiPlay`.

    Returns
    -------
    MultiCorrection
    """
    if not isinstance(model, mimo.MimoModel):
        raise InputTypeError(f"model must be a MimoModel, got {type(model).__name__}")
    model_iterations = _checks.iterations(model_iterations, "model_iterations")
    if rig is not None and not callable(rig):
        raise InputTypeError(f"rig must be callable or None, got {type(rig).__name__}")
    if after_play is not None and not callable(after_play):
        raise InputTypeError("after_play must be callable or None")
    out = MultiCorrection(np.zeros((0, 0)), model.rate_hz, model)

    def recorder(source: str) -> Callable[[int, Any, Any], None]:
        def on_play(k: int, pred: NDArray[np.float64], fits: NDArray[np.float64]) -> None:
            p = MultiPlay(source, k, last["u"], last["y"], fits, pred, levels.get(k, 1.0))
            out.plays.append(p)
            if after_play is not None:
                after_play(p)

        return on_play

    last: dict[str, NDArray[np.float64]] = {}
    levels: dict[int, float] = {}

    def tap(plant: MultiPlant) -> MultiPlant:
        def played(u: NDArray[np.float64]) -> NDArray[np.float64]:
            y = np.asarray(plant(u), dtype=np.float64)
            last["u"], last["y"] = u.copy(), y
            return y

        return played

    mres = mimo.iterate(
        reference,
        tap(_model_sim(model)),
        model,
        iterations=model_iterations,
        gain=gain,
        limits=limits,
        min_improvement=None,
        model_update=False,
        max_change=None,
        on_play=recorder("model"),
    )
    out.reference = np.asarray(_checks.real_array(reference, "reference"), dtype=np.float64)
    out.drive = mres.drive
    if rig is None:
        return out
    rres = mimo.iterate(
        out.reference,
        tap(rig),
        model,
        initial_drive=mres.drive,
        iterations=iterations,
        target_fit=target_fit,
        gain=gain,
        limits=limits,
        on_play=recorder("rig"),
    )
    out.drive = rres.drive
    return out


def _diagonal(model: mimo.MimoModel, j: int) -> mimo.MimoModel:
    return mimo.MimoModel(
        model.f_hz,
        model.H[:, j : j + 1, j : j + 1],
        model.coherence[:, j : j + 1],
        model.bands[j : j + 1],
        model.rate_hz,
        model.inputs[j : j + 1],
        model.outputs[j : j + 1],
        model.method,
    )


def run_per_channel(
    reference: ArrayLike,
    model: mimo.MimoModel,
    rig: MultiPlant,
    *,
    model_iterations: int = 3,
    iterations: int = 3,
    after_play: Callable[[MultiPlay], Any] | None = None,
) -> MultiCorrection:
    """Every channel corrected on its own, with the same plays (the single-axis way).

    Channel i's drive is corrected from channel i's error only, with the
    diagonal element H_ii of the same FRF as its model (the same inverse and the
    same learning, one channel at a time), all channels played together: the
    coupling is a disturbance each channel's correction does not know. Needs
    n_u == n_y (drive i paired with response i).

    Parameters
    ----------
    reference : array_like, shape (n, n_y)
        Targets.
    model : ilcrig.mimo.MimoModel
        The identified model; only its diagonal is used.
    rig : callable
        The multi-axis plant.
    model_iterations, iterations : int, optional
        Updates on each channel's model, then rig plays after the first.
    after_play : callable, optional
        Called with every rig :class:`MultiPlay`.

    Returns
    -------
    MultiCorrection
        ``how="per-channel"``; its plays are the rig plays.
    """
    if not isinstance(model, mimo.MimoModel):
        raise InputTypeError(f"model must be a MimoModel, got {type(model).__name__}")
    if model.n_u != model.n_y:
        raise InputError(
            f"per-channel correction pairs drive i with response i; the model is "
            f"{model.n_y} x {model.n_u}"
        )
    if not callable(rig):
        raise InputTypeError(f"rig must be callable, got {type(rig).__name__}")
    model_iterations = _checks.iterations(model_iterations, "model_iterations")
    iterations = _checks.iterations(iterations)
    r = np.asarray(_checks.real_array(reference, "reference"), dtype=np.float64)
    if r.ndim != 2 or r.shape[1] != model.n_y:
        raise InputError(f"reference must be (n, {model.n_y}), got {r.shape}")
    corrs, drives = [], []
    for j in range(model.n_u):
        mj = _diagonal(model, j)
        res = mimo.iterate(
            r[:, j : j + 1],
            _model_sim(mj),
            mj,
            iterations=model_iterations,
            min_improvement=None,
            model_update=False,
            max_change=None,
        )
        drives.append(res.drive)
        corrs.append(mimo.Corrector(r[:, j : j + 1], mj))
    out = MultiCorrection(r, model.rate_hz, model, how="per-channel")
    u = np.hstack(drives)
    best = -np.inf
    for k in range(iterations + 1):
        y = np.asarray(rig(u.copy()), dtype=np.float64)
        fits = np.array(
            [corrs[j].record(u[:, j : j + 1], y[:, j : j + 1])[0] for j in range(model.n_u)]
        )
        p = MultiPlay("rig", k, u.copy(), y, fits)
        out.plays.append(p)
        if after_play is not None:
            after_play(p)
        if p.worst > best:
            best, out.drive = p.worst, u.copy()
        if k < iterations:
            u = np.hstack([c.next_drive() for c in corrs])
    return out


def model_record(model: mimo.MimoModel, stimulus_desc: dict[str, Any]) -> dict[str, Any]:
    """model.json content of a multi-axis model: its dict, the stimulus, the time.

    Parameters
    ----------
    model : ilcrig.mimo.MimoModel
    stimulus_desc : dict
        How the identification data were made.

    Returns
    -------
    dict
    """
    if not isinstance(model, mimo.MimoModel):
        raise InputTypeError(f"model must be a MimoModel, got {type(model).__name__}")
    if not isinstance(stimulus_desc, dict):
        raise InputTypeError(f"stimulus_desc must be a dict, got {type(stimulus_desc).__name__}")
    d = model.to_dict()
    d["stimulus"] = stimulus_desc
    d["created"] = _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds")
    d["ilcrig_version"] = __version__
    return d


def rig_inputs(axes: int) -> tuple[str, ...]:
    """The drive channels of a rig of `axes` axes: ``("axis1_mm", ..., "axisN_mm")``.

    Parameters
    ----------
    axes : int
        N.

    Returns
    -------
    tuple of str
    """
    n = _checks.integer(axes, "axes", lo=1)
    return tuple(f"axis{a}_mm" for a in range(1, n + 1))


def rig_outputs(axes: int, measure: str = "position") -> tuple[str, ...]:
    """The response channels of a rig of `axes` axes that a correction targets.

    Parameters
    ----------
    axes : int
        N.
    measure : {"position", "accel", "both"}, optional
        Every axis's measured position (``axis<a>_mm``), every axis's remote
        sensor (``axis<a>_m/s2``, the four-poster's spindle accelerations),
        or both (the positions first).

    Returns
    -------
    tuple of str
        N or 2N column names.
    """
    measure = _checks.one_of(measure, "measure", (*RIG_MEASURES, "both"))
    units = list(RIG_MEASURES.values()) if measure == "both" else [RIG_MEASURES[measure]]
    n = _checks.integer(axes, "axes", lo=1)
    return tuple(f"axis{a}_{unit}" for unit in units for a in range(1, n + 1))


def rig_channels(outputs: Sequence[str], axes: int) -> list[tuple[int, str]]:
    """Where a rig of `axes` axes measures each response channel of `outputs`.

    Parameters
    ----------
    outputs : sequence of str
        Names of :func:`rig_outputs` (``axis3_mm``, ``axis1_m/s2``, ...).
    axes : int
        N.

    Returns
    -------
    list of (int, str)
        ``(axis - 1, unit)`` of each, the unit one of :data:`RIG_MEASURES`'.

    Raises
    ------
    InputError
        A name that is no channel of such a rig (another unit, another axis).
    """
    if isinstance(outputs, str) or not outputs:
        raise InputError("outputs must be a non-empty sequence of channel names")
    out = []
    for column in outputs:
        name, _, unit = str(column).rpartition("_")
        digits = name[4:] if name.startswith("axis") else ""
        if not (unit in RIG_MEASURES.values() and digits.isdigit() and 1 <= int(digits) <= axes):
            raise InputError(
                f"{column!r} is not a response channel of a rig of {axes} axes (those are "
                f"{', '.join(rig_outputs(axes, 'both'))})"
            )
        out.append((int(digits) - 1, unit))
    return out


def _rig_axes(rig: Any, method: str) -> int:
    """The rig's ``axes``, or InputTypeError when it is not a rig with `method`."""
    if not callable(getattr(rig, method, None)) or not hasattr(rig, "axes"):
        raise InputTypeError(f"rig must have axes and {method}(), got {type(rig).__name__}")
    return _checks.integer(rig.axes, "rig.axes", lo=1)


def rig_plant(rig: Any, outputs: Sequence[str]) -> MultiPlant:
    """A rig target of N axes as a :data:`MultiPlant`: ``u (n, N) mm -> y (n, n_y)``.

    Each call is one :meth:`ilcrig.session.Rig.play_axes` (with the remote
    sensors when an output is an acceleration), its channels picked in the
    order of `outputs`: the plant of :func:`run_correction` and
    :func:`identify_rig`.

    Parameters
    ----------
    rig : ilcrig.session.Rig
        Or anything with ``axes`` and ``play_axes(u, accel=bool)`` returning
        ``positions_mm`` and ``accel_m_s2`` (n, N).
    outputs : sequence of str
        The response channels, names of :func:`rig_outputs` (``axis3_mm``,
        ``axis1_m/s2``, ...), e.g. a model's ``outputs``.

    Returns
    -------
    callable
        ``plant(drive (n, N) mm) -> response (n, len(outputs))``, mm and m/s^2.

    Raises
    ------
    InputError
        An output that is no channel of this rig.
    """
    picks = rig_channels(outputs, _rig_axes(rig, "play_axes"))
    accel = any(unit == RIG_MEASURES["accel"] for _, unit in picks)

    def plant(drive: NDArray[np.float64]) -> NDArray[np.float64]:
        got = rig.play_axes(drive, accel=accel)
        by_unit = {
            RIG_MEASURES["position"]: got.positions_mm,
            RIG_MEASURES["accel"]: got.accel_m_s2,
        }
        return np.column_stack([by_unit[unit][:, a] for a, unit in picks])

    return plant


def rig_limits(rig: Any, names: Sequence[str] = ()) -> mimo.DriveLimits:
    """The drive limits of every axis of a rig target (its per-axis software limits).

    Parameters
    ----------
    rig : ilcrig.session.Rig
        Or anything with ``axes`` and ``read_param(name, axis=a)``.
    names : sequence of str, optional
        The drive channels' names, for the messages (default :func:`rig_inputs`).

    Returns
    -------
    ilcrig.mimo.DriveLimits
        One :class:`ilcrig.limits.Limits` per axis
        (:func:`ilcrig.workflow.rig_limits` of that axis), and the target's
        warp limit as a :class:`ilcrig.mimo.Differential` ``"warp"`` when it
        has one (2 axes or more: LIMIT_WARP > 0 on the axes' WARP_WEIGHT),
        less the rounding of the drive on the wire (half a ``RIG_DRIVE`` LSB
        per axis, times its weight), so that a drive within it is within the
        target's.
    """
    from ilcrig import protocol, workflow

    axes = _rig_axes(rig, "read_param")
    warp: tuple[mimo.Differential, ...] = ()
    if axes > 1:
        warp_mm = float(rig.read_param("LIMIT_WARP"))
        w = tuple(float(rig.read_param("WARP_WEIGHT", axis=a)) for a in range(1, axes + 1))
        if warp_mm > 0 and any(w):
            drive = protocol.load_database().get_message_by_name("RIG_DRIVE")
            half_lsb_mm = 0.5 * float(drive.get_signal_by_name("SAMPLE0").scale)
            warp = (mimo.Differential("warp", w, warp_mm - half_lsb_mm * sum(map(abs, w))),)
    return mimo.DriveLimits(
        tuple(workflow.rig_limits(rig, a) for a in range(1, axes + 1)),
        differential=warp,
        names=tuple(names) or rig_inputs(axes),
    )


def within_differential(
    drive: ArrayLike, limits: mimo.DriveLimits, share: float = 0.8
) -> tuple[NDArray[np.float64], float]:
    """A drive scaled down, if need be, so that every combination limit keeps a margin.

    For a built-in stimulus (its level is ours to choose), not for a user's
    drive (that is checked and refused).

    Parameters
    ----------
    drive : array_like, shape (n, n_u)
        mm.
    limits : ilcrig.mimo.DriveLimits
        Its ``differential`` limits are used (e.g. a four-poster's warp).
    share : float, optional
        The part of each bound the scaled drive may reach, default 0.8.

    Returns
    -------
    drive : ndarray, shape (n, n_u)
        mm; `drive` itself when it is within.
    scale : float
        The factor applied, in (0, 1].
    """
    if not isinstance(limits, mimo.DriveLimits):
        raise InputTypeError(f"limits must be a DriveLimits, got {type(limits).__name__}")
    u = _checks.real_array(drive, "drive")
    if u.ndim != 2:
        raise InputError(f"drive must be 2-D (n, n_u), got shape {u.shape}")
    share = _checks.positive(share, "share")
    scale = 1.0
    for d in limits.differential:
        peak = float(np.max(np.abs(u @ np.asarray(d.weights)), initial=0.0))
        if peak > share * d.max_mm:
            scale = min(scale, share * d.max_mm / peak)
    return (u * scale if scale < 1.0 else u), scale
