"""Iterative learning control of a drive, on a model or on the rig.

Update (off-line, non-causal), per frequency f::

    u[k+1] = u[k] + W(f) gain L(f) e[k],     e[k] = r - y[k],
    L = conj(P) / (|P|^2 + lambda^2)

with P the plant estimate (:class:`ilcrig.estimate.PlantEstimate`: the ARX
model inside its trusted band, refined per frequency from every play on the
rig), lambda = 1e-4 of the peak of |P| inside the band (so an ARX model's
extrapolation far outside its band, which can peak at thousands, never
weakens the inverse inside it), and W the correction weight: 1 inside the
trusted band (and where the plays taught the estimate), 0 outside. So
**outside the band the drive is left exactly as it was**: a model that does
not know the rig there cannot make the rig worse there. The one exception is
below the band's lower edge, with ``low_asymptote``: there the estimate is
the position loop's DC asymptote (a position loop tracks a constant) and the
drive is corrected on it; :func:`ilcrig.workflow.run_correction` does so
from the model iterations on, so ``rig 0`` corrects the low band too (on the
family of mismatched rigs it moved rig 0 by -0.19 to +4.04 points, median
0; tests/host/test_robust_correction.py bounds it). An optional Q filter
``1 / (1 + (f/fc)^16)`` (`q_cutoff_hz`) further limits the correction.

**Safe by default.**

- Before the first play, :func:`convergence_check` evaluates the error
  factor ``sup_f |1 - W Q gain L P|`` on the frequencies the update touches
  (P = the model, or another model given as the plant estimate); when it is
  not below 1, :func:`iterate` refuses (ConvergenceError) or, with
  ``on_divergence="warn"``, warns and goes on. Outside the band the factor is
  exactly 1: the error there is neither corrected nor made worse.
- Every drive is checked against the rig limits before it is played
  (:class:`ilcrig.limits.Limits`: stroke, velocity and acceleration on the
  drive's own samples and steps, as the target checks them, plus the stroke
  on the motion the estimate predicts); a violation raises
  :class:`ilcrig.errors.LimitError` naming the limit and the sample index.
- **A limit on how much the drive may change per play**: an update whose rms
  exceeds :data:`MAX_CHANGE` (100 %) of the drive's rms is scaled down to it
  (the result says so in ``IlcResult.scaled``): no single play takes a big
  untested step.
- A play that is worse than the best one is never the starting point of the
  next update: the loop goes back to the best drive and takes half the
  step it took from it.
- The result is always the best drive played (at full level).

**Learning from every play** (``model_update=True``, the default on the rig):
after each play the estimate takes the plays' measured FRF where it is
significant (see :mod:`ilcrig.estimate`), so a rig that differs from its
model (a nonlinear specimen's operating point, a drift, a band the
identification did not excite) converges in one or two plays instead of
crawling.

**Reduced first play** (``first_play_level=0.5``, RPC practice on a new
specimen): the first drive is played at that level; its response, scaled back
by 1/level, is the estimate of the full-level response, and the loop goes on
at full level. A reduced play is recorded but is never the result.

Every drive is ramped in and out over :data:`EDGE_TAPER_S` so that it starts
and ends at rest (the non-causal update spreads a little past the ends).
"""

from __future__ import annotations

import warnings
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ilcrig import _checks, metrics, signals
from ilcrig.arx import ArxModel
from ilcrig.band import Band
from ilcrig.errors import ConvergenceError, ConvergenceWarning, InputError, InputTypeError
from ilcrig.estimate import PlantEstimate
from ilcrig.inverse import q_filter_response
from ilcrig.limits import DEFAULT_LIMITS, Limits

__all__ = [
    "EDGE_TAPER_S",
    "MAX_CHANGE",
    "ConvergenceCheck",
    "Corrector",
    "IlcResult",
    "convergence_check",
    "default_settings",
    "iterate",
]

Plant = Callable[[NDArray[np.float64]], ArrayLike]

#: Every updated drive is ramped in and out over this time, s.
EDGE_TAPER_S = 0.05
#: Q-filter Butterworth order (each pass of the equivalent filtfilt).
Q_ORDER = 8
#: Regularisation of the inverse relative to the peak of |P| inside the band.
REL_REG = 1e-4
#: Largest rms of one update, as a fraction of the drive's rms.
MAX_CHANGE = 1.0


@dataclass(frozen=True)
class ConvergenceCheck:
    """Result of the convergence check.

    Attributes
    ----------
    sup : float
        ``sup_f |1 - W Q gain L P|`` over the frequencies the update touches.
    f_hz : float
        Frequency of the supremum, Hz.
    ok : bool
        ``sup < 1``.
    """

    sup: float
    f_hz: float
    ok: bool


@dataclass
class IlcResult:
    """Outcome of :func:`iterate`.

    Attributes
    ----------
    drive : ndarray, shape (n,)
        Best drive played at full level (highest fit), mm.
    response : ndarray, shape (n,)
        Plant response to `drive`, mm.
    history : list of float
        Fit (eq. 9, %) of every drive played, in order; ``history[0]`` is the
        initial drive, ``history[k]`` the drive after k updates.
    predicted : list of float
        The fit the estimate predicted for each play before it was played.
    best_index : int
        Index into `history` of `drive`.
    drives : list of ndarray, shape (n,)
        Every drive played, in order (as played: scaled by `levels`).
    levels : list of float
        The level each drive was played at (1 but for a reduced first play).
    gain : float
        Learning gain used.
    band : Band
        The identification band the corrections stayed in.
    check : ConvergenceCheck
        The convergence check made before iterating.
    scaled : list of int
        Updates scaled down by the per-play change limit (their play index).
    stop_reason : str
        ``"iterations"``, ``"target_fit"`` or ``"no_improvement"``.
    """

    drive: NDArray[np.float64]
    response: NDArray[np.float64]
    history: list[float]
    predicted: list[float]
    best_index: int
    drives: list[NDArray[np.float64]] = field(repr=False)
    levels: list[float]
    gain: float
    band: Band
    check: ConvergenceCheck
    scaled: list[int]
    stop_reason: str


def _model(model: object, name: str) -> None:
    if not isinstance(model, ArxModel):
        raise InputTypeError(f"{name} must be an ArxModel, got {type(model).__name__}")


def default_settings(model: ArxModel) -> tuple[float, float | None]:
    """Default (gain, q_cutoff_hz) from a model.

    Parameters
    ----------
    model : ArxModel
        The model, with ``validation_fit`` when known.

    Returns
    -------
    gain : float
        1.0, whatever the model's validation fit. A low validation fit says
        the record holds what the model cannot explain (noise, the slow wander
        seal friction and flow asymmetry give), not that the model is wrong
        where it corrects: the trusted band keeps the correction where the
        model agrees with the measured FRF, the plays' own FRF refines it
        (:mod:`ilcrig.estimate`), a play worse than the best is never built
        on, and :data:`MAX_CHANGE` bounds every step. A gain of 0.5 halves the
        error per play at best, and a rig would need four plays, not two.
    q_cutoff_hz : None
        No Q filter: the trusted band alone limits the correction.
    """
    _model(model, "model")
    return 1.0, None


def _regularisation(p: NDArray[np.complex128], w: NDArray[np.float64]) -> float:
    mag = np.abs(p)
    inside = mag[w > 0]
    peak = float(np.max(inside)) if inside.size else float(np.max(mag))
    return (REL_REG * peak) ** 2


def convergence_check(
    model: ArxModel,
    *,
    gain: float,
    q_cutoff_hz: float | None = None,
    plant_model: ArxModel | None = None,
    band: Band | None = None,
    n_freq: int = 8192,
) -> ConvergenceCheck:
    """Evaluate ``sup_f |1 - W Q gain L P|`` where the update acts.

    Parameters
    ----------
    model : ArxModel
        Model whose regularised inverse is L.
    gain : float
        Learning gain.
    q_cutoff_hz : float or None, optional
        Q cutoff, Hz (None: Q = 1).
    plant_model : ArxModel, optional
        The plant estimate P; default `model` itself. Passing another model
        checks a deliberate mismatch.
    band : Band, optional
        The correction band; default the model's trusted band.
    n_freq : int, optional
        Grid points from 0 to Nyquist.

    Returns
    -------
    ConvergenceCheck
    """
    _model(model, "model")
    gain = _checks.real(gain, "gain")
    q_cutoff_hz = _checks.optional_real(q_cutoff_hz, "q_cutoff_hz", lo=0.0, lo_open=True)
    if plant_model is not None:
        _model(plant_model, "plant_model")
    if band is not None and not isinstance(band, Band):
        raise InputTypeError(f"band must be a Band or None, got {type(band).__name__}")
    n_freq = _checks.integer(n_freq, "n_freq", lo=2)
    est = PlantEstimate(model, band, learn=False)
    f = np.linspace(0.0, model.rate_hz / 2, int(n_freq))
    w = est.weight(f) * q_filter_response(f, q_cutoff_hz, Q_ORDER)
    p_hat = model.frequency_response(f)
    lam2 = _regularisation(p_hat, w)
    inv = np.conj(p_hat) / (np.abs(p_hat) ** 2 + lam2)
    p = p_hat if plant_model is None else plant_model.frequency_response(f)
    m = np.abs(1.0 - w * gain * inv * p)
    m[w <= 0] = 0.0  # untouched there: the error is left exactly as it is
    i = int(np.argmax(m))
    return ConvergenceCheck(sup=float(m[i]), f_hz=float(f[i]), ok=bool(m[i] < 1.0))


class Corrector:
    """One drive correction, play by play: the update, the prediction, the best drive.

    :func:`iterate` runs it against a plant callable; the file-based rig loop
    runs it one play at a time (record each play with :meth:`record`, ask
    for :meth:`next_drive`). The same plays recorded in the same order give
    the same drives, bit for bit.

    Parameters
    ----------
    reference : array_like, shape (n,)
        Reference r, mm, at ``model.rate_hz``.
    model : ArxModel
        The identified model.
    gain : float, optional
        Learning gain; default :func:`default_settings`.
    q_cutoff_hz : float, optional
        Extra zero-phase low-pass of the correction, Hz.
    band : Band, optional
        Identification band; default the model's.
    learn : bool, optional
        Refine the estimate from the plays (False for plays on the model).
    max_change : float or None, optional
        Largest update rms as a fraction of the drive's rms (:data:`MAX_CHANGE`);
        None: no limit (for iterations on the model itself).
    low_asymptote : bool, optional
        The estimate's DC asymptote below the band
        (:class:`ilcrig.estimate.PlantEstimate`); default `learn`.
    """

    def __init__(
        self,
        reference: ArrayLike,
        model: ArxModel,
        *,
        gain: float | None = None,
        q_cutoff_hz: float | None = None,
        band: Band | None = None,
        learn: bool = True,
        max_change: float | None = MAX_CHANGE,
        low_asymptote: bool | None = None,
    ) -> None:
        _model(model, "model")
        self.reference = _checks.signal(reference, "reference", min_len=8)
        if not np.any(self.reference):
            raise InputError("reference is identically zero")
        if band is not None and not isinstance(band, Band):
            raise InputTypeError(f"band must be a Band or None, got {type(band).__name__}")
        self.model = model
        self.rate_hz = model.rate_hz
        g_def, q_def = default_settings(model)
        self.gain = g_def if gain is None else float(gain)
        if not np.isfinite(self.gain) or self.gain <= 0:
            raise InputError(f"gain must be positive, got {gain}")
        self.q_cutoff_hz = (
            q_def if q_cutoff_hz is None else _checks.positive(q_cutoff_hz, "q_cutoff_hz")
        )
        self.max_change = None if max_change is None else _checks.positive(max_change, "max_change")
        self.estimate = PlantEstimate(model, band, learn=learn, low_asymptote=low_asymptote)
        self.drives: list[NDArray[np.float64]] = []
        self.responses: list[NDArray[np.float64]] = []
        self.levels: list[float] = []
        self.fits: list[float] = []
        self.scaled: list[int] = []
        self._best: int | None = None
        self._step: NDArray[np.float64] | None = None  # the last update, from the base
        self._base: int | None = None

    # ------------------------------------------------------------ plays

    def predicted_fit(self, drive: ArrayLike, level: float = 1.0) -> float:
        """The fit the estimate predicts for playing `drive` at `level`.

        Parameters
        ----------
        drive : array_like, shape (n,)
            Full-level drive, mm.
        level : float, optional
            Level it will be played at.

        Returns
        -------
        float
            %, against the reference (scaled by `level`).
        """
        u = level * _checks.signal(drive, "drive")
        return metrics.fit(self.estimate.predict(u), level * self.reference)

    def predicted_motion(self, drive: ArrayLike) -> NDArray[np.float64]:
        """The motion the estimate predicts for `drive` (for the stroke check), mm.

        Parameters
        ----------
        drive : array_like, shape (n,)
            mm.

        Returns
        -------
        ndarray, shape (n,)
        """
        return self.estimate.predict(drive)

    def record(self, drive: ArrayLike, response: ArrayLike, level: float = 1.0) -> float:
        """Record one play of `drive` at `level` with its measured `response`.

        Parameters
        ----------
        drive : array_like, shape (n,)
            The full-level drive (it was played as ``level * drive``), mm.
        response : array_like, shape (n,)
            The measured response, mm.
        level : float, optional
            Play level, 0 < level <= 1.

        Returns
        -------
        float
            The fit of the response to the reference (scaled by `level`), %.
        """
        u = _checks.signal(drive, "drive")
        y = _checks.signal(response, "plant response")
        _checks.same_length(u, y, "drive and plant response")
        _checks.same_length(u, self.reference, "drive and reference")
        if not 0 < level <= 1:
            raise InputError(f"level must be in (0, 1], got {level}")
        fit = metrics.fit(y, level * self.reference)
        self.estimate.add_play(level * u, y)
        self.drives.append(u.copy())
        self.responses.append(y.copy())
        self.levels.append(float(level))
        self.fits.append(fit)
        k = len(self.fits) - 1
        if level == 1.0 and (self._best is None or fit > self.fits[self._best]):
            self._best = k
        return fit

    @property
    def best_index(self) -> int | None:
        """The best full-level play so far (None before one)."""
        return self._best

    # ------------------------------------------------------------ update

    def _correction(self, error: NDArray[np.float64]) -> NDArray[np.float64]:
        est = self.estimate
        q = self.q_cutoff_hz

        def resp(f: NDArray[np.float64]) -> NDArray[np.complex128]:
            p = est.response(f)
            w = est.weight(f) * q_filter_response(f, q, Q_ORDER)
            lam2 = _regularisation(p, w)
            return np.asarray(
                w * self.gain * np.conj(p) / (np.abs(p) ** 2 + lam2), dtype=np.complex128
            )

        return est.filter(error, resp)

    def next_drive(self) -> NDArray[np.float64]:
        """The next drive to play (full level), from the plays recorded so far.

        Returns
        -------
        ndarray, shape (n,)
            mm. Before any play: the reference itself.
        """
        r = self.reference
        if not self.drives:
            return r.copy()
        k = len(self.drives) - 1
        last_fit = self.fits[k]
        if (
            self._best is not None
            and self._base is not None
            and self._step is not None
            and k != self._best
            and self.levels[k] == 1.0
            and last_fit < self.fits[self._best]
        ):
            # the last step made it worse: go back to the best drive, half the step
            self._step = 0.5 * self._step
            u = self.drives[self._best] + self._step
            return signals.taper(u, self.rate_hz, min(EDGE_TAPER_S, 0.1 * u.size / self.rate_hz))
        base = k
        y = self.responses[k] / self.levels[k]  # a reduced play: the full-level estimate
        step = self._correction(r - y)
        u_rms = float(np.sqrt(np.mean(self.drives[base] ** 2)))
        s_rms = float(np.sqrt(np.mean(step**2)))
        if self.max_change is not None and u_rms > 0 and s_rms > self.max_change * u_rms:
            step *= self.max_change * u_rms / s_rms
            self.scaled.append(k + 1)
        self._base, self._step = base, step
        u = self.drives[base] + step
        return signals.taper(u, self.rate_hz, min(EDGE_TAPER_S, 0.1 * u.size / self.rate_hz))


def _play(
    plant: Plant, drive: NDArray[np.float64], limits: Limits, corr: Corrector, level: float
) -> NDArray[np.float64]:
    u = level * drive
    limits.check(u, corr.rate_hz, motion=corr.predicted_motion(u))
    y = _checks.signal(plant(u.copy()), "plant response")
    _checks.same_length(u, y, "drive and plant response")
    return y


def iterate(
    reference: ArrayLike,
    plant: Plant,
    model: ArxModel,
    *,
    initial_drive: ArrayLike | None = None,
    iterations: int = 3,
    target_fit: float | None = None,
    limits: Limits | None = None,
    gain: float | None = None,
    q_cutoff_hz: float | None = None,
    band: Band | None = None,
    on_divergence: str = "raise",
    min_improvement: float | None = 0.0,
    model_update: bool = True,
    first_play_level: float = 1.0,
    max_change: float | None = MAX_CHANGE,
    low_asymptote: bool | None = None,
    on_play: Callable[[int, float, float], object] | None = None,
) -> IlcResult:
    """Correct a drive by ILC so that ``plant(drive)`` tracks `reference`.

    Parameters
    ----------
    reference : array_like, shape (n,)
        Reference r, mm, at ``model.rate_hz``: at least ``10 * (na + nb +
        nk)`` samples of the model (:func:`ilcrig._checks.min_record`).
    plant : callable
        ``plant(drive) -> response``: drive and response both shape (n,), mm,
        at ``model.rate_hz``. The model itself (``model.simulate``), a
        simulator or the rig over CAN. Called ``iterations + 1`` times at
        most: once for the initial drive, then once after each update.
    model : ArxModel
        The identified model (with its trusted band).
    initial_drive : array_like, shape (n,), optional
        First drive, mm. Default: the reference (no correction).
    iterations : int, optional
        Maximum number of updates, 0 .. 1000. Default 3.
    target_fit : float, optional
        Stop as soon as a full-level drive reaches this fit, %, in (0, 100].
    limits : Limits, optional
        Drive limits; None means the default rig's limits
        (:data:`ilcrig.limits.DEFAULT_LIMITS`), never "no limits".
    gain : float, optional
        Learning gain, 0 < gain <= 1 normally. Default from
        :func:`default_settings`.
    q_cutoff_hz : float, optional
        Extra zero-phase low-pass of the correction, Hz. Default none.
    band : Band, optional
        The band to correct in; default the model's trusted band.
    on_divergence : {"raise", "warn"}, optional
        What to do when the convergence condition fails before iterating.
    min_improvement : float or None, optional
        Stop when a drive improves the fit over the best before it by no more
        than this many points (default 0: stop when it stops improving).
        None disables this stop.
    model_update : bool, optional
        Learn from every play (see :mod:`ilcrig.estimate`). Default True;
        False for plays on the model itself.
    first_play_level : float, optional
        Level of the first play, 0 < level <= 1 (default 1).
    max_change : float or None, optional
        Largest update rms as a fraction of the drive's rms (default
        :data:`MAX_CHANGE`); None: no limit.
    low_asymptote : bool or None, optional
        Correct below the band's lower edge on the position loop's DC
        asymptote (:class:`ilcrig.estimate.PlantEstimate`). None (default):
        as `model_update`, so on a rig from the first play on. True: from the
        start; with ``model_update=False`` and `plant` the estimate's own
        :meth:`~ilcrig.estimate.PlantEstimate.simulate` these are the model
        iterations of :func:`ilcrig.workflow.run_correction`, and on the rig
        the first play is then predicted by that same estimate.
    on_play : callable, optional
        Called as ``on_play(index, predicted_fit, fit)`` after each play.

    Returns
    -------
    IlcResult

    Raises
    ------
    ConvergenceError
        When the convergence condition fails and ``on_divergence="raise"``;
        raised before the plant is called.
    LimitError
        When a proposed drive violates a limit; raised before it is played.
    InputError
        On bad arguments or a plant response of the wrong shape.
    """
    _model(model, "model")
    r = _checks.signal(reference, "reference", min_len=8)
    _checks.record_length(r.size, model.na, model.nb, model.nk, "reference")
    if not callable(plant):
        raise InputTypeError(f"plant must be callable, got {type(plant).__name__}")
    iterations = _checks.iterations(iterations)
    target_fit = _checks.target_fit(target_fit)
    min_improvement = _checks.optional_real(min_improvement, "min_improvement")
    model_update = _checks.flag(model_update, "model_update")
    on_divergence = _checks.one_of(on_divergence, "on_divergence", ("raise", "warn"))
    if limits is not None and not isinstance(limits, Limits):
        raise InputTypeError(f"limits must be a Limits or None, got {type(limits).__name__}")
    if band is not None and not isinstance(band, Band):
        raise InputTypeError(f"band must be a Band or None, got {type(band).__name__}")
    first_play_level = _checks.real(
        first_play_level, "first_play_level", lo=0.0, lo_open=True, hi=1.0
    )
    if on_play is not None and not callable(on_play):
        raise InputTypeError(f"on_play must be callable or None, got {type(on_play).__name__}")
    if gain is not None:
        gain = _checks.gain(gain)
    corr = Corrector(
        r,
        model,
        gain=gain,
        q_cutoff_hz=q_cutoff_hz,
        band=band,
        learn=model_update,
        max_change=max_change,
        low_asymptote=low_asymptote,
    )
    lim = DEFAULT_LIMITS if limits is None else limits
    chk = convergence_check(
        model, gain=corr.gain, q_cutoff_hz=corr.q_cutoff_hz, band=corr.estimate.band
    )
    if not chk.ok:
        msg = (
            f"monotonic-convergence condition fails: sup |1 - W Q gain L P| = {chk.sup:.3g} "
            f">= 1 at {chk.f_hz:.1f} Hz (gain {corr.gain:g}, Q cutoff {corr.q_cutoff_hz} Hz)"
        )
        if on_divergence == "raise":
            raise ConvergenceError(msg)
        warnings.warn(msg, ConvergenceWarning, stacklevel=2)

    r = corr.reference
    u = r.copy() if initial_drive is None else _checks.signal(initial_drive, "initial_drive")
    _checks.same_length(u, r, "initial_drive and reference")
    predicted: list[float] = []
    reason = "iterations"
    for k in range(int(iterations) + 1):
        level = first_play_level if k == 0 else 1.0
        predicted.append(corr.predicted_fit(u, level))
        y = _play(plant, u, lim, corr, level)
        fit = corr.record(u, y, level)
        if on_play is not None:
            on_play(k, predicted[-1], fit)
        best = corr.best_index
        if best is not None and target_fit is not None and corr.fits[best] >= target_fit:
            reason = "target_fit"
            break
        if k == int(iterations):
            break
        if (
            min_improvement is not None
            and k > 0
            and corr.levels[k - 1] == 1.0
            and best is not None
            and fit
            - max(f for f, lv in zip(corr.fits[:k], corr.levels[:k], strict=True) if lv == 1.0)
            <= min_improvement
        ):
            reason = "no_improvement"
            break
        u = corr.next_drive()
    best = corr.best_index
    if best is None:  # only a reduced play: nothing at full level to return
        raise InputError("no drive was played at full level; give iterations >= 1")
    return IlcResult(
        drive=corr.drives[best],
        response=corr.responses[best],
        history=list(corr.fits),
        predicted=predicted,
        best_index=best,
        drives=[d if lv == 1.0 else lv * d for d, lv in zip(corr.drives, corr.levels, strict=True)],
        levels=list(corr.levels),
        gain=corr.gain,
        band=corr.estimate.band,
        check=chk,
        scaled=list(corr.scaled),
        stop_reason=reason,
    )
