"""The multi-axis paths of ``ilcrig stimulus``, ``identify`` and ``correct``.

:mod:`ilcrig.cli` calls these when a command is multi-axis: ``stimulus
multisine|pink --axes N``; ``identify`` with ``--axes N`` or several
``--signal``; ``correct`` with a multi-axis model.json (``"kind": "mimo"``).
They read and write files (:mod:`ilcrig.io`) and stand on
:mod:`ilcrig.multiaxis`.

Off-line (``identify --drive U --response Y``, ``correct --offline``) the bus
is never opened. Otherwise they play on a target of N axes over CAN (the
rig the command's bus options open, :meth:`ilcrig.session.Rig.play_axes`):
``identify --axes N`` plays the built-in orthogonal multisines (or
``--stimulus``) and identifies the responses ``--measure`` names (every
axis's position ``axis<a>_mm``, its remote sensor ``axis<a>_m/s2``, or
both); ``correct`` iterates on the rig with the model's responses, which must
be such channels.
"""

from __future__ import annotations

import argparse
import functools
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ilcrig import _files, io, mimo, multiaxis, protocol, report, signals
from ilcrig.errors import DataFileError, InputError, LimitError, UsageError

__all__: list[str] = []


def _columns(chans: Sequence[io.Channel]) -> tuple[str, ...]:
    return tuple(c.column for c in chans)


def stimulus(args: argparse.Namespace, say: Callable[[str], None]) -> int:
    """``stimulus multisine|pink --axes N``: n_u channels ``axis1_mm`` ...

    Parameters
    ----------
    args : argparse.Namespace
        The parsed options.
    say : callable
        Prints one line.

    Returns
    -------
    int
        Exit status 0.
    """
    n = int(args.axes)
    if args.kind == "road":
        raise UsageError(
            "--axes cannot be used with road (ilcrig.roads.wheel_tracks makes the "
            "four tracks of a vehicle)"
        )
    if args.kind == "multisine":
        if args.duration_given:
            raise UsageError(
                "--duration cannot be used with multisine --axes (its length is "
                "--axes x --periods x --period)"
            )
        band = args.band if args.band_given else multiaxis.ID_BAND_HZ
        x, _ = multiaxis.identification_drives(
            n,
            args.rate,
            period_s=args.period,
            periods=args.periods,
            band_hz=band,
            rms_mm=multiaxis.ID_RMS_MM if args.rms is None else args.rms,
            seed=args.seed,
        )
        what = (
            f"{n} orthogonal multisine experiments of {args.periods} x {args.period:g} s "
            f"({band[0]:g}-{band[1]:g} Hz, amplitude ~ f^{multiaxis.ID_SLOPE:g})"
        )
    else:
        for opt in ("period", "periods"):
            if getattr(args, f"{opt}_given"):
                raise UsageError(f"--{opt} is for multisine --axes")
        rms = 5.0 if args.rms is None else args.rms
        x = np.column_stack(
            [
                signals.pink_noise(
                    args.rate,
                    args.duration,
                    band_hz=args.band,
                    rms_mm=rms,
                    taper_s=0.5,
                    seed=args.seed + j,
                )
                for j in range(n)
            ]
        )
        what = f"{n} independent pink noises, {args.duration:g} s"
    chans = [io.Channel(x[:, j], args.rate, f"axis{j + 1}", "mm") for j in range(n)]
    with _files.transaction():
        io.write_channels(args.output, chans)
    rms_all = float(np.sqrt(np.mean(x**2)))
    say(f"wrote {args.output}: {what} at {args.rate:g} Hz, {rms_all:.3g} mm rms per channel")
    return 0


#: Opens the rig of the bus options: ``with open_rig(args) as (rig, bar)``.
OpenRig = Callable[[argparse.Namespace], Any]


def identify(
    args: argparse.Namespace, say: Callable[[str], None], open_rig: OpenRig | None = None
) -> int:
    """``identify`` on several drive channels: off-line, or on the rig.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed options.
    say : callable
        Prints one line.
    open_rig : callable, optional
        Opens the rig of the bus options (``cli._open_rig``); needed unless
        ``--drive`` and ``--response`` are given.

    Returns
    -------
    int
        Exit status 0.
    """
    if args.drive is None:
        assert open_rig is not None
        return _identify_rig(args, say, open_rig)
    u_ch = io.read_signals(args.drive, args.signal, unit="mm")
    if args.axes is not None and len(u_ch) != args.axes:
        raise DataFileError(
            args.drive, f"has {len(u_ch)} drive channels {_columns(u_ch)}, --axes says {args.axes}"
        )
    if len(u_ch) < 2:
        raise DataFileError(
            args.drive, "has one drive channel: a multi-axis model needs two or more"
        )
    y_ch = io.read_signals(args.response, args.response_signal, rate_hz=u_ch[0].rate_hz)
    n = u_ch[0].samples.size
    if y_ch[0].samples.size != n:
        raise DataFileError(
            args.response, f"has {y_ch[0].samples.size} samples, the drive {args.drive} has {n}"
        )
    for c in (*u_ch, *y_ch):
        if c.conversion:
            say(f"{args.drive if c in u_ch else args.response}: {c.conversion}")
    u = np.column_stack([c.samples for c in u_ch])
    y = np.column_stack([c.samples for c in y_ch])
    stim = {
        "kind": "file",
        "drive": str(args.drive),
        "response": str(args.response),
        "method": args.method,
        "period_s": args.period,
    }
    return _write_model(
        args, say, (u, y, u_ch[0].rate_hz), (_columns(u_ch), _columns(y_ch)), stim, args.drive
    )


def _identify_rig(args: argparse.Namespace, say: Callable[[str], None], open_rig: OpenRig) -> int:
    """``identify --axes N`` on the rig: play the identification, fit, write."""
    if args.duration is not None:
        raise UsageError(
            "--duration cannot be used with --axes (the built-in multi-axis stimulus is N "
            f"experiments of {multiaxis.ID_PERIODS} periods of --period s)"
        )
    file_u = None
    if args.stimulus is not None:
        file_u = io.read_signals(args.stimulus, args.signal, unit="mm")
        for c in file_u:
            if c.conversion:
                say(f"{args.stimulus}: {c.conversion}")
        if args.axes is not None and len(file_u) != args.axes:
            raise DataFileError(
                args.stimulus,
                f"has {len(file_u)} drive channels {_columns(file_u)}, --axes says {args.axes}",
            )
    measure = args.measure or "position"
    source = str(args.stimulus or "the built-in stimulus")
    with open_rig(args) as (rig, bar):
        where = f"the target on {rig.channel_info} node {rig.node}"
        axes = rig.axes
        if axes < 2:
            raise UsageError(f"{where} has one axis (its AXES): identify it without --axes")
        if args.axes is not None and args.axes != axes:
            raise UsageError(f"--axes {args.axes}: {where} has {axes} axes (its AXES)")
        rate = rig.rate_hz
        stim: dict[str, Any]
        if file_u is not None:
            if len(file_u) != axes:
                raise DataFileError(
                    args.stimulus,
                    f"has {len(file_u)} drive channels {_columns(file_u)}; {where} has {axes} axes",
                )
            io.check_rate(args.stimulus, file_u[0], rate)
            u = np.column_stack([c.samples for c in file_u])
            inputs = _columns(file_u)
            stim = {"kind": "file", "file": str(args.stimulus), "period_s": args.period}
        else:
            period = multiaxis.ID_PERIOD_S if args.period is None else args.period
            u, stim = multiaxis.identification_drives(axes, rate, period_s=period)
            inputs = multiaxis.rig_inputs(axes)
            args.period = period
        limits = multiaxis.rig_limits(rig, inputs)
        if file_u is None:  # the built-in multisines keep 20 % from the rig's warp limit
            u, scale = multiaxis.within_differential(u, limits)
            if scale < 1.0:
                stim["rms_mm"] *= scale
                say(
                    f"identify: the multisines at {scale:.2f} of their level "
                    f"({stim['rms_mm']:.2f} mm rms), within 80 % of the rig's warp limit"
                )
        try:
            limits.check(u, rate)
        except LimitError as exc:
            raise DataFileError(source, str(exc)) from None
        outputs = multiaxis.rig_outputs(axes, measure)
        bar.name("identify", "rig", 0)
        y = np.asarray(multiaxis.rig_plant(rig, outputs)(u))
        stim.update(method=args.method, measure=measure, rig=f"{rig.channel_info} node {rig.node}")
    return _write_model(args, say, (u, y, rate), (inputs, outputs), stim, source)


def _write_model(
    args: argparse.Namespace,
    say: Callable[[str], None],
    record: tuple[np.ndarray, np.ndarray, float],
    names: tuple[Sequence[str], Sequence[str]],
    stim: dict[str, Any],
    source: str,
) -> int:
    """Identify the model of ``record = (u, y, rate_hz)`` and write -o."""
    u, y, rate = record
    try:
        model = multiaxis.identify(
            u, y, rate, period_s=args.period, method=args.method, inputs=names[0], outputs=names[1]
        )
    except ValueError as exc:
        raise DataFileError(source, str(exc)) from None
    with _files.transaction():
        io.write_json(args.output, multiaxis.model_record(model, stim))
    say(model.describe())
    for name, b in zip(model.outputs, model.bands, strict=True):
        say(f"{name}: {b.describe()}")
    say(f"wrote {args.output}")
    return 0


def _reference(args: argparse.Namespace, model: mimo.MimoModel) -> np.ndarray:
    """The reference's channels in the model's output order, in the model's units."""
    chans = io.read_channels(args.reference)
    if args.signal:
        picked = io.read_signals(args.reference, args.signal, rate_hz=model.rate_hz)
    else:
        by_col = {c.column: c for c in chans}
        if all(o in by_col for o in model.outputs):
            picked = [by_col[o] for o in model.outputs]
        elif len(chans) == model.n_y:
            picked = chans
        else:
            raise DataFileError(
                args.reference,
                f"has channels {_columns(chans)}; the model's responses are {model.outputs} "
                "(pick them in order with --signal)",
            )
        io.check_rate(args.reference, picked[0], model.rate_hz)
    if len(picked) != model.n_y:
        raise DataFileError(
            args.reference, f"gives {len(picked)} channels; the model has {model.n_y} responses"
        )
    for c, o in zip(picked, model.outputs, strict=True):
        if c.unit != io._split_column(o)[1]:
            raise DataFileError(
                args.reference,
                f"channel {c.column!r} is in {c.unit or 'no unit'!r}; the model's response "
                f"{o!r} is in {io._split_column(o)[1]!r}",
            )
    r = np.column_stack([c.samples for c in picked])
    if not np.all(np.any(r != 0, axis=0)):
        raise DataFileError(args.reference, "has a channel of all zeros: nothing to track")
    if r.shape[0] < 256:
        raise DataFileError(args.reference, f"has {r.shape[0]} samples; at least 256 are needed")
    return r


def correct(
    args: argparse.Namespace,
    record: dict[str, Any],
    say: Callable[[str], None],
    open_rig: OpenRig | None = None,
) -> int:
    """``correct REFERENCE --model mimo.json``: model iterations, then rig iterations.

    Off-line (``--offline``) the model iterations only; otherwise the rig
    iterations on the target of the bus options, whose axes must be the
    model's drives and whose response channels (``axis<a>_mm``,
    ``axis<a>_m/s2``) the model's responses.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed options.
    record : dict
        The model file's JSON.
    say : callable
        Prints one line.
    open_rig : callable, optional
        Opens the rig of the bus options (``cli._open_rig``); needed without
        ``--offline``.

    Returns
    -------
    int
        Exit status 0.
    """
    try:
        model = mimo.MimoModel.from_dict(record)
    except ValueError as exc:
        raise DataFileError(args.model, str(exc)) from None
    if args.axes is not None and args.axes != model.n_u:
        raise DataFileError(args.model, f"has {model.n_u} drives, --axes says {args.axes}")
    if not args.offline:
        if args.first_play_level is not None:
            raise UsageError(
                "--first-play-level cannot be used with a multi-axis model (single-axis only)"
            )
        try:  # before the bus: are they a rig's channels at all?
            multiaxis.rig_channels(model.outputs, protocol.AXES_MAX)
        except InputError:
            raise DataFileError(
                args.model,
                f"is a multi-axis model of the responses {model.outputs}, which are not a rig "
                "target's channels (axis<a>_mm, axis<a>_m/s2): correct it off-line (--offline)",
            ) from None
    r = _reference(args, model)
    name = Path(args.reference).stem
    say(model.describe())
    say(
        f"{'reference':>18} | {'iteration':>9} | {'source':>6} | worst fit % | "
        + " ".join(f"{o:>12}" for o in model.outputs)
    )

    def row(p: multiaxis.MultiPlay) -> None:
        say(
            f"{name:>18} | {p.index:>9} | {p.source:>6} | {p.worst:11.3f} | "
            + " ".join(f"{f:12.3f}" for f in p.fits)
        )

    run = functools.partial(
        multiaxis.run_correction,
        r,
        model,
        model_iterations=args.model_iterations,
        gain=args.gain,
        after_play=row,
    )
    if args.offline:
        res = run(None)
    else:
        assert open_rig is not None
        with open_rig(args) as (rig, _):
            where = f"the target on {rig.channel_info} node {rig.node}"
            if rig.axes != model.n_u:
                raise DataFileError(
                    args.model, f"has {model.n_u} drives; {where} has {rig.axes} axes (its AXES)"
                )
            io.check_model_rate(args.model, model.rate_hz, rig.rate_hz)
            try:
                plant = multiaxis.rig_plant(rig, model.outputs)
            except InputError as exc:
                raise DataFileError(args.model, str(exc)) from None
            res = run(
                plant,
                iterations=3 if args.iterations is None else args.iterations,
                target_fit=args.target_fit,
                limits=multiaxis.rig_limits(rig, model.inputs),
            )
    drives = [
        io.Channel(res.drive[:, j], model.rate_hz, *(io._split_column(c)[0], "mm"))
        for j, c in enumerate(model.inputs)
    ]
    with _files.transaction():
        io.write_channels(args.output, drives)
        if args.summary:
            io.write_json(args.summary, res.summary(name))
        if args.report:
            sections = res.report_sections(name)
            report.write_report(args.report, sections, title=f"ilcrig correct: {name} (multi-axis)")
    where = "model" if args.offline else "rig"
    worst = max(p.worst for p in res.plays if p.source == where)
    say(
        f"wrote {args.output} ({model.n_u} drive channels; {where} fit, worst channel "
        f"{worst:.3f} %)"
    )
    return 0
