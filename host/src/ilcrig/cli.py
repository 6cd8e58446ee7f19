"""The ``ilcrig`` command: stimulus, play, identify, correct, demo.

Exit codes: 0 success, 2 usage or input error (bad file, bad option, a drive
beyond a limit, ILC refused), 3 rig or capture failure (fault, invalid
capture, no target answering), 130 Ctrl-C. Errors are one line on stderr.

Warnings (numpy's, the ILC's) are printed after a successful command, one
line each (``ilcrig: warning: ...``); a failed command prints its one error
line only.

Every option is checked when it is parsed, by the rule the API applies
(:mod:`ilcrig._options` over :mod:`ilcrig._checks`), and every output path
before any work and before the bus is opened (:func:`ilcrig._files.preflight`),
so a usage error is always exit 2. A command's outputs are written in one
:func:`ilcrig._files.transaction`: all of them or none.

Ctrl-C: :func:`main` installs its handler (:mod:`ilcrig._sigint`) before
anything heavy is imported (numpy, scipy, matplotlib and python-can are
imported inside the commands), so from then on Ctrl-C is exit 130 with one
line and no output written.

The command is thin: it parses options, reads and writes files
(:mod:`ilcrig.io`, :mod:`ilcrig.report`), opens the rig
(:mod:`ilcrig.session`), and runs the use cases of :mod:`ilcrig.workflow`,
printing one row per play.
"""

from __future__ import annotations

import argparse
import contextlib
import functools
import importlib
import os
import sys
import warnings
from collections.abc import Iterator, Sequence
from math import ceil, floor
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ilcrig import __version__, _options, _sigint
from ilcrig.errors import ConvergenceError, InputError, RigError, UsageError

if TYPE_CHECKING:
    from ilcrig import workflow
    from ilcrig.arx import ArxModel
    from ilcrig.io import Channel

__all__ = ["EXIT_INPUT", "EXIT_INTERRUPT", "EXIT_OK", "EXIT_RIG", "build_parser", "main"]

EXIT_OK, EXIT_INPUT, EXIT_RIG, EXIT_INTERRUPT = 0, 2, 3, 130
#: Exit status of an internal error (a bug: please report it).
EXIT_BUG = 1
#: Subcommands defined in modules of their own, loaded by name when the parser
#: is built (python-can's interface registry habit): each module has
#: ``add_parser(subparsers)``, which sets the command's ``func``. So this
#: module and the demo both stand on :mod:`ilcrig.workflow` and neither
#: imports the other.
_PLUGINS = ("ilcrig.demo",)
#: Output extensions of each kind of file a command writes.
SIGNAL_OUT = (".csv", ".npz", ".rsp", ".drv", ".tim")
JSON_OUT = (".json",)
#: The rig this run has opened, True while it opens, False before (for the
#: Ctrl-C message: whether a stop was confirmed, see ``Rig.stop_confirmed``).
_state: dict[str, Any] = {"rig": False}


# --------------------------------------------------------------------------
# small helpers
# --------------------------------------------------------------------------


def _err(msg: str) -> None:
    print(f"ilcrig: error: {' '.join(msg.split())}", file=sys.stderr, flush=True)


def _say(msg: str = "") -> None:
    print(msg, flush=True)


class _ProgressBar:
    """A tqdm bar on stderr per play when stderr is a TTY; else nothing.

    Used as a rig's ``on_progress`` callback (``(received, total)``) and as the
    workflow's ``before_play`` observer, which names the next bar.
    """

    def __init__(self) -> None:
        self.enabled = sys.stderr.isatty()
        self.desc = "play"
        self._bar: Any = None

    def name(self, label: str, source: str, index: int) -> None:
        self.close()
        self.desc = f"{label} {source} {index}".strip()

    def __call__(self, done: int, total: int) -> None:
        if not self.enabled:
            return
        if self._bar is None:
            from tqdm import tqdm

            self._bar = tqdm(
                total=total,
                desc=self.desc,
                unit="sample",
                unit_scale=True,
                leave=False,
                file=sys.stderr,
                dynamic_ncols=True,
            )
        self._bar.update(done - self._bar.n)
        if done >= total:
            self.close()

    def close(self) -> None:
        if self._bar is not None:
            self._bar.close()
            self._bar = None


def _row(rec: workflow.PlayRecord, label: str) -> None:
    from ilcrig import workflow

    pred = "" if rec.predicted_fit is None else f"{rec.predicted_fit:9.3f}"
    level = "" if rec.level == 1.0 else f"  (played at level {rec.level:g})"
    _say(f"{label:>18} | {rec.index:>9} | {rec.source:>6} | {pred:>11} | {rec.fit:9.3f}{level}")
    if rec.source == "rig" and rec.disagrees:
        assert rec.fit is not None and rec.predicted_fit is not None
        _say(
            f"{'':>18}   note: the estimate predicted {rec.predicted_fit:.3f} % and the rig "
            f"gave {rec.fit:.3f} %: more than {workflow.PREDICTION_TOLERANCE:g} points apart, "
            "the model is not the rig here (the next update learns from this play)"
        )


def _table_head() -> str:
    return (
        f"{'reference':>18} | {'iteration':>9} | {'source':>6} | {'predicted %':>11} | {'fit %':>9}"
    )


def _read_mm(
    path: str, signal: str | None, rate_hz: float | None = None, option: str = ""
) -> Channel:
    """A length channel in mm (converted from m, cm, um, in, and said so)."""
    from ilcrig import io

    ch = io.read_signal(path, signal, rate_hz=rate_hz, unit="mm")
    if ch.conversion:
        _say(f"{path}: {ch.conversion}")
    return ch


def _single(values: list[str] | None, option: str, why: str = "") -> str | None:
    """The one channel of a repeatable option (None if not given); several are an error."""
    if not values:
        return None
    if len(values) > 1:
        raise UsageError(f"{option} is given {len(values)} times; {why or 'one channel here'}")
    return values[0]


def _multi_axis(args: argparse.Namespace) -> bool:
    """Whether identify is asked for several drive channels (--axes or several --signal)."""
    return args.axes is not None or len(args.signal or []) > 1


def _refuse(options: Sequence[str], why: str) -> None:
    """UsageError naming the `options` given that make no sense here."""
    if options:
        raise UsageError(f"{', '.join(options)} cannot be used {why}")


def _given(args: argparse.Namespace, **dests: str) -> list[str]:
    return [opt for dest, opt in dests.items() if getattr(args, dest) is not None]


# --------------------------------------------------------------------------
# bus / rig
# --------------------------------------------------------------------------


@contextlib.contextmanager
def _open_rig(args: argparse.Namespace) -> Iterator[Any]:
    """The rig of the bus options, with a progress bar on every play."""
    from ilcrig import session

    bar = _ProgressBar()
    _state["rig"] = True
    with session.Rig.open(
        args.interface,
        args.channel,
        node=_options.BUS_DEFAULTS["node"] if args.node is None else args.node,
        timeout_s=_options.BUS_DEFAULTS["timeout_s"] if args.timeout_s is None else args.timeout_s,
        heartbeat_timeout_ms=args.heartbeat_timeout_ms,
    ) as rig:
        _state["rig"] = rig
        rig.on_progress = bar
        try:
            yield rig, bar
        finally:
            bar.close()


def _outputs(*outs: tuple[str, Any, str, tuple[str, ...], str], inputs: Sequence[Any] = ()) -> None:
    from ilcrig import _files

    _files.preflight(
        [_files.Output(opt, path, kind, exts, what) for opt, path, kind, exts, what in outs],
        [p for p in inputs if p is not None],
    )


def cmd_stimulus(args: argparse.Namespace) -> int:
    from ilcrig import _checks, _files, io, workflow

    args.duration_given, args.band_given = args.duration is not None, args.band is not None
    args.duration = 20.0 if args.duration is None else args.duration
    args.band = (0.5, 100.0) if args.band is None else args.band
    if args.axes is None:
        _refuse(_given(args, period="--period", periods="--periods"), "without --axes")
    if args.kind != "road":
        _refuse(_given(args, road_class="--road-class", speed="--speed"), f"with {args.kind}")
    _checks.n_samples(args.rate, args.duration, rate_name="--rate", duration_name="--duration")
    band = _checks.band(args.band, "--band", args.rate)
    if args.kind == "road" and band[0] <= 0:
        raise UsageError(f"--band LO must be > 0 for road (the high-pass corner), got {band[0]:g}")
    if args.kind != "road" and floor(band[1] * args.duration) < max(
        1, ceil(band[0] * args.duration)
    ):
        raise UsageError(
            f"--band {band[0]:g}:{band[1]:g} holds no frequency line of a {args.duration:g} s "
            f"{args.kind} (the lines are {1 / args.duration:g} Hz apart)"
        )
    _outputs(("-o", args.output, "file", SIGNAL_OUT, "a signal"))
    if args.axes is not None:
        from ilcrig import _cli_mimo

        args.period_given, args.periods_given = args.period is not None, args.periods is not None
        args.period = 10.0 if args.period is None else args.period
        args.periods = 3 if args.periods is None else args.periods
        return _cli_mimo.stimulus(args, _say)
    x, desc = workflow.stimulus(
        args.kind,
        rate_hz=args.rate,
        duration_s=args.duration,
        band_hz=band,
        rms_mm=args.rms,
        road_class=args.road_class or "C",
        speed_kmh=60.0 if args.speed is None else args.speed,
        seed=args.seed,
    )
    with _files.transaction():
        io.write_signal(args.output, x, args.rate)
    _say(
        f"wrote {args.output}: {args.kind}, {args.duration:g} s at {args.rate:g} Hz, "
        f"{desc['rms_mm']:g} mm rms"
    )
    return EXIT_OK


def cmd_play(args: argparse.Namespace) -> int:
    from ilcrig import _files, io, workflow

    _outputs(("-o", args.output, "file", SIGNAL_OUT, "a signal"), inputs=[args.drive])
    drive = _read_mm(
        args.drive,
        _single(
            args.signal, "--signal", "ilcrig play plays one axis (N axes: identify --axes, correct)"
        ),
    )
    with _open_rig(args) as (rig, _):
        io.check_rate(args.drive, drive, rig.rate_hz)
        _within_limits(args.drive, workflow.rig_limits(rig), drive.samples, rig.rate_hz)
        if args.force:
            y, f = rig.play_with_force(drive.samples)
        else:
            y = rig.play(drive.samples)
    with _files.transaction():
        if args.force:
            io.write_channels(
                args.output,
                [
                    io.Channel(y, drive.rate_hz, "displacement", "mm"),
                    io.Channel(f, drive.rate_hz, "force", "N"),
                ],
            )
        else:
            io.write_signal(args.output, y, drive.rate_hz)
    _say(
        f"played {drive.samples.size} samples; wrote {args.output}"
        + (" (displacement_mm, force_N)" if args.force else "")
    )
    return EXIT_OK


def cmd_identify(args: argparse.Namespace) -> int:
    from ilcrig import _checks, _files, io, workflow
    from ilcrig.errors import DataFileError

    offline = args.drive is not None or args.response is not None
    if offline and (args.drive is None or args.response is None):
        raise UsageError("identify off-line needs both --drive and --response")
    if offline:
        _refuse(
            _given(args, stimulus="--stimulus", duration="--duration", measure="--measure")
            + _options.bus_options_given(args),
            "with --drive/--response (off-line: no stimulus is played, no bus is opened)",
        )
    elif args.response_signal is not None:
        raise UsageError("--response-signal needs --response")
    elif args.signal is not None and args.stimulus is None:
        raise UsageError("--signal needs --stimulus or --drive (the file it picks a channel of)")
    if not _multi_axis(args):
        _refuse(
            _given(args, period="--period", method="--method", measure="--measure"),
            "without --axes",
        )
    _outputs(
        ("-o", args.output, "file", JSON_OUT, "a JSON model"),
        inputs=[args.drive, args.response, args.stimulus],
    )
    if _multi_axis(args):
        from ilcrig import _cli_mimo

        args.method = args.method or "multisine"
        return _cli_mimo.identify(args, _say, _open_rig)
    args.signal = _single(args.signal, "--signal", "several drive channels need --axes")
    args.response_signal = _single(
        args.response_signal, "--response-signal", "several responses need --axes"
    )
    stim: dict[str, Any]
    if offline:
        u_ch = _read_mm(args.drive, args.signal)
        y_ch = _read_mm(args.response, args.response_signal, rate_hz=u_ch.rate_hz)
        if y_ch.samples.size != u_ch.samples.size:
            raise DataFileError(
                args.response,
                f"has {y_ch.samples.size} samples, the drive {args.drive} has {u_ch.samples.size}",
            )
        _record(args.drive, u_ch.samples.size, 10, 10, args.max_delay)
        u, y, rate = u_ch.samples, y_ch.samples, u_ch.rate_hz
        stim = {"kind": "file", "drive": str(args.drive), "response": str(args.response)}
    else:
        file_u = None if args.stimulus is None else _read_mm(args.stimulus, args.signal)
        if file_u is not None:
            _record(args.stimulus, file_u.samples.size, 10, 10, args.max_delay)
        with _open_rig(args) as (rig, bar):
            rate = rig.rate_hz
            if file_u is not None:
                io.check_rate(args.stimulus, file_u, rate)
                u = file_u.samples
                stim = {"kind": "file", "file": str(args.stimulus)}
            else:
                duration = 20.0 if args.duration is None else args.duration
                n = _checks.n_samples(
                    rate, duration, rate_name="the rig's rate", duration_name="--duration"
                )
                _checks.record_length(n, 10, 10, args.max_delay, "--duration")
                u, stim = workflow.identification_stimulus(rate, duration)
            _within_limits(
                args.stimulus or "the built-in stimulus", workflow.rig_limits(rig), u, rate
            )
            bar.name("identify", "rig", 0)
            y = rig.play(u)
            stim["rig"] = f"{rig.channel_info} node {rig.node}"
    model = workflow.fit_model(u, y, rate, args.max_delay)
    record = workflow.model_record(model, stim, workflow.frf_record(u, y, rate))
    with _files.transaction():
        io.write_json(args.output, record)
    _say(workflow.describe(model))
    _say(workflow.describe_band(model))
    _say(f"wrote {args.output}")
    return EXIT_OK


def _within_limits(path: str, limits: Any, x: Any, rate_hz: float) -> None:
    """The rig's limits check, its message naming the file the drive came from."""
    from ilcrig.errors import DataFileError, LimitError

    try:
        limits.check(x, rate_hz)
    except LimitError as exc:
        raise DataFileError(path, str(exc)) from None


def _record(path: str, n: int, na: int, nb: int, nk: int) -> None:
    """The record in `path` is long enough for a model of (na, nb, nk), or DataFileError."""
    from ilcrig import _checks
    from ilcrig.errors import DataFileError

    try:
        _checks.record_length(n, na, nb, nk, "the record")
    except InputError as exc:
        raise DataFileError(path, str(exc).replace("the record ", "", 1)) from None


def cmd_correct(args: argparse.Namespace) -> int:
    from ilcrig import io, workflow
    from ilcrig.errors import DataFileError

    if args.offline:
        _refuse(
            _given(
                args,
                iterations="--iterations",
                target_fit="--target-fit",
                first_play_level="--first-play-level",
            )
            + _options.bus_options_given(args),
            "with --offline (model iterations only, no bus)",
        )
    _outputs(
        ("-o", args.output, "file", SIGNAL_OUT, "a drive signal"),
        *(
            [("--summary", args.summary, "file", JSON_OUT, "a JSON summary")]
            if args.summary
            else []
        ),
        *([("--report", args.report, "report", (), "")] if args.report else []),
        inputs=[args.reference, args.model],
    )
    raw = io.read_json(args.model)
    if raw.get("kind") == "mimo":
        from ilcrig import _cli_mimo

        return _cli_mimo.correct(args, raw, _say, _open_rig)
    if args.axes is not None and args.axes != 1:
        raise DataFileError(args.model, f"is a single-axis model; --axes says {args.axes}")
    model, record = io.read_model(args.model)
    ref = _read_mm(
        args.reference,
        _single(args.signal, "--signal", f"{args.model} is a single-axis model"),
        rate_hz=model.rate_hz,
    )
    _record(args.reference, ref.samples.size, model.na, model.nb, model.nk)
    if not ref.samples.any():
        raise DataFileError(args.reference, "is all zeros: there is nothing to track")
    name = Path(args.reference).stem
    _say(workflow.describe(model))
    _say(workflow.describe_band(model))
    _say(_table_head())

    def row(rec: workflow.PlayRecord) -> None:
        _row(rec, name)

    run = functools.partial(
        workflow.run_correction,
        ref.samples,
        model,
        label=name,
        model_iterations=args.model_iterations,
        gain=args.gain,
        after_play=row,
    )
    if args.offline:
        res = run(None)
    else:
        with _open_rig(args) as (rig, bar):
            io.check_model_rate(args.model, model.rate_hz, rig.rate_hz)
            res = run(
                rig,
                limits=workflow.rig_limits(rig),
                iterations=3 if args.iterations is None else args.iterations,
                target_fit=args.target_fit,
                first_play_level=1.0 if args.first_play_level is None else args.first_play_level,
                before_play=bar.name,
            )
    frf = record.get("frf")
    _write_outputs(args, res, name, model, frf if isinstance(frf, dict) else None)
    where = "rig" if res.rig_plays is not None else "model"
    _say(f"wrote {args.output} ({where} fit {res.best_fit:.3f} %)")
    return EXIT_OK


def _write_outputs(
    args: argparse.Namespace,
    res: workflow.Correction,
    name: str,
    model: ArxModel,
    frf: dict[str, list[float]] | None,
) -> None:
    """-o, --summary and --report: all of them or none."""
    from ilcrig import _files, io, report, workflow

    with _files.transaction():
        io.write_signal(args.output, res.drive, res.rate_hz, name="drive")
        if args.summary:
            io.write_json(args.summary, res.summary(name))
        if args.report:
            sec = report.Section(
                name,
                res.reference,
                res.rate_hz,
                res.plays(),
                workflow.describe(model) + "; " + workflow.describe_band(model),
                model=model,
                frf=frf,
            )
            report.write_report(args.report, [sec], title=f"ilcrig correct: {name}")


def cmd_iterate(args: argparse.Namespace) -> int:
    """The file-based rig loop: start a run, record a response, or show the status."""
    from ilcrig import _files, io, run

    start_opts = _given(
        args,
        model="--model",
        format="--format",
        target_fit="--target-fit",
        max_rms_error="--max-rms-error",
        psd_tolerance_db="--psd-tolerance-db",
        damage_ratio="--damage-ratio",
        psd_band="--psd-band",
        max_plays="--max-plays",
        window="--window",
        first_play_level="--first-play-level",
        stroke_mm="--stroke-mm",
        velocity_mm_s="--velocity-mm-s",
        acceleration_mm_s2="--acceleration-mm-s2",
    )
    if args.status:
        if args.reference is not None or args.response is not None:
            raise UsageError("--status takes only --dir")
        _refuse(start_opts + _given(args, report="--report", signal="--signal"), "with --status")
        step = run.Run(args.dir).status_step()
    elif args.response is not None:
        if args.reference is not None:
            raise UsageError(
                "--response records a play of a started run: give --dir and --response only "
                "(the reference and the model are the run's)"
            )
        _refuse(start_opts, "with --response (the run's options are set when it starts)")
        if args.report:
            _outputs(("--report", args.report, "report", (), ""))
        r = run.Run(args.dir)
        step = r.record(
            args.response,
            _single(args.signal, "--signal", "iterate is single-axis"),
            accept_delay_change=args.accept_delay_change,
        )
        if args.report:
            _iterate_report(r, args.report)
    else:
        if args.reference is None or args.model is None:
            raise UsageError(
                "iterate needs REFERENCE --model M --dir RUN to start a run, --dir RUN "
                "--response FILE to record a play, or --dir RUN --status"
            )
        _refuse(
            ["--accept-delay-change"] if args.accept_delay_change else [], "when starting a run"
        )
        if args.report:
            _outputs(("--report", args.report, "report", (), ""))
        model, record = io.read_model(args.model)
        ref = _read_mm(
            args.reference,
            _single(args.signal, "--signal", "iterate is single-axis"),
            rate_hz=model.rate_hz,
        )
        _record(args.reference, ref.samples.size, model.na, model.nb, model.nk)
        opts = run.Options(
            target_fit=99.5 if args.target_fit is None else args.target_fit,
            max_rms_error_pct=args.max_rms_error,
            psd_tolerance_db=args.psd_tolerance_db,
            damage_ratio=args.damage_ratio,
            psd_band_hz=args.psd_band,
            max_plays=6 if args.max_plays is None else args.max_plays,
            windows=list(args.window or []),
            first_play_level=1.0 if args.first_play_level is None else args.first_play_level,
        )
        from ilcrig.limits import DEFAULT_LIMITS, Limits

        opts.limits = Limits(
            stroke_mm=args.stroke_mm or DEFAULT_LIMITS.stroke_mm,
            velocity_mm_s=args.velocity_mm_s or DEFAULT_LIMITS.velocity_mm_s,
            acceleration_mm_s2=args.acceleration_mm_s2 or DEFAULT_LIMITS.acceleration_mm_s2,
        )
        fmt = args.format or run.default_format(args.reference)
        _files.check_output_dir(args.dir, "run")
        r, step = run.Run.start(args.dir, ref, str(args.reference), model, record, fmt, opts)
        if args.report:
            _iterate_report(r, args.report)
    for line in step.lines:
        _say(line)
    return EXIT_OK


def _iterate_report(r: Any, directory: str) -> None:
    """A report of every play of run `r` so far."""
    from ilcrig import _files, io, metrics, report, workflow

    ref = r.reference.samples
    plays = []
    for p, d in zip(r.state["plays"], r.state["drives"], strict=False):
        u = io.read_signal(r.path / d["file"]).samples
        y = io.read_signal(r.path / p["response"]).samples
        plays.append(
            workflow.PlayRecord(
                "rig",
                p["index"],
                u,
                y,
                p["fit"],
                metrics.rms_error(y, p["level"] * ref),
                p["predicted_fit"],
                p["level"],
            )
        )
    frf = r.model_record.get("frf")
    sec = report.Section(
        Path(r.state["reference"]["file"]).stem,
        ref,
        r.rate_hz,
        plays,
        workflow.describe(r.model) + "; " + workflow.describe_band(r.model),
        model=r.model,
        frf=frf if isinstance(frf, dict) else None,
    )
    with _files.transaction():
        report.write_report(directory, [sec], title=f"ilcrig iterate: {r.path}")


# --------------------------------------------------------------------------
# parser and main
# --------------------------------------------------------------------------


def _axes_option(s: argparse.ArgumentParser, what: str) -> None:
    s.add_argument(
        "--axes",
        type=_options.integer("--axes", 1, 64),
        default=None,
        metavar="N",
        help=what,
    )


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``ilcrig``.

    Returns
    -------
    argparse.ArgumentParser
    """
    from ilcrig import _checks

    num, count = _options.number, _options.integer
    p = _options.Parser(
        prog="ilcrig",
        description="Drive-signal correction for "
        "servo-hydraulic test rigs (ARX + stable inverse + ILC over CAN).",
    )
    p.add_argument("--version", action="version", version=f"ilcrig {__version__}")
    sub = p.add_subparsers(dest="command", required=True, metavar="COMMAND")
    positive = {"lo": 0.0, "lo_open": True}

    s = sub.add_parser("stimulus", help="write a multisine, pink-noise or road stimulus")
    s.add_argument("kind", choices=("multisine", "pink", "road"))
    s.add_argument(
        "--duration", type=num("--duration", **positive), default=None, help="s (default 20)"
    )
    s.add_argument(
        "--rate", type=num("--rate", **positive), default=1000.0, help="Hz (default 1000)"
    )
    s.add_argument(
        "--band",
        type=_options.band,
        default=None,
        help="LO:HI Hz, 0 <= LO < HI <= rate/2 (default 0.5:100; multisine --axes 0.5:80)",
    )
    _axes_option(
        s,
        "drive channels: multisine writes N orthogonal experiments back to back, "
        "pink N independent noises",
    )
    s.add_argument(
        "--period",
        type=num("--period", **positive),
        default=None,
        help="multisine --axes: period, s (default 10)",
    )
    s.add_argument(
        "--periods",
        type=count("--periods", 3, 1000),
        default=None,
        help="multisine --axes: periods per experiment, the first a transient (default 3)",
    )
    s.add_argument(
        "--rms",
        type=num("--rms", **positive),
        default=None,
        help="mm rms (default multisine 1, pink 1.5, road 8)",
    )
    s.add_argument(
        "--road-class",
        default=None,
        choices=list("ABCDEFGH"),
        help="ISO 8608 class (road only, default C)",
    )
    s.add_argument(
        "--speed",
        type=num("--speed", **positive),
        default=None,
        help="km/h (road only, default 60)",
    )
    s.add_argument(
        "--seed",
        type=_options.rule("--seed", _checks.seed, int, "an integer"),
        default=0,
        help="integer >= 0 (default 0)",
    )
    s.add_argument("-o", "--output", required=True, help="output file: " + " ".join(SIGNAL_OUT))
    s.set_defaults(func=cmd_stimulus)

    s = sub.add_parser("play", help="play a drive on the rig and record the response")
    s.add_argument("drive", help="drive file, displacement in mm (m, cm, um, in converted)")
    s.add_argument("--signal", action="append", help="channel of DRIVE: name or 1-based number")
    s.add_argument("-o", "--output", required=True, help="response file: " + " ".join(SIGNAL_OUT))
    s.add_argument(
        "--force",
        action="store_true",
        help="also record the load cell (second channel force_N; the plant needs a load cell)",
    )
    _options.add_bus_options(s)
    s.set_defaults(func=cmd_play)

    s = sub.add_parser("identify", help="fit an ARX model (on the rig, or from files)")
    s.add_argument(
        "-o", "--output", default="model.json", help="model file, .json (default model.json)"
    )
    s.add_argument("--stimulus", help="stimulus file to play instead of the built-in multisine")
    s.add_argument(
        "--duration",
        type=num("--duration", **positive),
        default=None,
        help="built-in stimulus length, s (default 20)",
    )
    s.add_argument("--drive", help="off-line: recorded drive (input) file")
    s.add_argument("--response", help="off-line: recorded response (output) file")
    s.add_argument(
        "--signal",
        action="append",
        help="channel of the stimulus/drive file: name or number (repeatable with --axes: the "
        "drive channels, in order)",
    )
    s.add_argument(
        "--response-signal",
        action="append",
        help="channel of the response file (repeatable with --axes: the responses, in order; "
        "default every channel)",
    )
    _axes_option(
        s,
        "multi-axis identification: N drive channels (off-line default every channel of "
        "--drive, or the --signal list; on the rig its N axes, played together)",
    )
    s.add_argument(
        "--period",
        type=num("--period", **positive),
        default=None,
        help="multi-axis: the orthogonal multisine's period, s (default: found from the drive; "
        "the built-in stimulus on the rig: 10)",
    )
    s.add_argument(
        "--measure",
        choices=("position", "accel", "both"),
        default=None,
        help="multi-axis on the rig: the responses identified, every axis's position "
        "axis<a>_mm (default), its remote sensor axis<a>_m/s2, or both",
    )
    s.add_argument(
        "--method",
        choices=("multisine", "h1"),
        default=None,
        help="multi-axis: orthogonal multisine experiments (default) or H1 of random drives",
    )
    s.add_argument(
        "--max-delay",
        type=_options.rule("--max-delay", _checks.max_delay, int, "an integer"),
        default=10,
        help=f"largest input delay searched, samples, 0..{_checks.MAX_DELAY} (default 10)",
    )
    _options.add_bus_options(s)
    s.set_defaults(func=cmd_identify)

    s = sub.add_parser("correct", help="correct a drive: model iterations, then rig iterations")
    s.add_argument("reference", help="reference file, displacement in mm (m, cm, um, in converted)")
    s.add_argument(
        "--signal",
        action="append",
        help="channel of REFERENCE: name or 1-based number (repeatable for a multi-axis model: "
        "its responses, in order)",
    )
    _axes_option(s, "the model's drive channels (a check: a multi-axis model.json is multi-axis)")
    s.add_argument("--model", required=True, help="model.json from identify")
    its = f"0..{_checks.MAX_ITERATIONS}"
    s.add_argument(
        "--model-iterations",
        type=count("--model-iterations", 0, _checks.MAX_ITERATIONS),
        default=3,
        help=f"updates on the model, {its} (3)",
    )
    s.add_argument(
        "--iterations",
        type=count("--iterations", 0, _checks.MAX_ITERATIONS),
        default=None,
        help=f"updates on the rig, {its} (3)",
    )
    s.add_argument(
        "--target-fit",
        type=_options.rule("--target-fit", _checks.target_fit, float),
        default=None,
        help="stop the rig at this fit, %%, in (0, 100]",
    )
    s.add_argument(
        "--gain",
        type=_options.rule("--gain", _checks.gain, float),
        default=None,
        help="learning gain > 0 (default from the model)",
    )
    s.add_argument(
        "--first-play-level",
        type=num("--first-play-level", lo=0.0, lo_open=True, hi=1.0),
        default=None,
        help="play the first corrected drive at this level, in (0, 1] (e.g. 0.5 on a new "
        "specimen); the loop goes on at full level (default 1)",
    )
    s.add_argument("--offline", action="store_true", help="model iterations only, no rig")
    s.add_argument(
        "-o", "--output", required=True, help="corrected drive file: " + " ".join(SIGNAL_OUT)
    )
    s.add_argument("--summary", help="summary file, .json")
    s.add_argument(
        "--report",
        help="report directory (plots, index.html, README.md); an "
        "existing one is replaced only if ilcrig wrote it",
    )
    _options.add_bus_options(s)
    s.set_defaults(func=cmd_correct)

    s = sub.add_parser(
        "iterate",
        help="iterate on any rig through drive and response files (start, record, status)",
        description="Start a run: iterate REFERENCE --model M --dir RUN. Record the response "
        "to the latest drive: iterate --dir RUN --response FILE. History: iterate --dir RUN "
        "--status.",
    )
    s.add_argument("reference", nargs="?", help="reference file (starts a run)")
    s.add_argument("--dir", required=True, help="the run directory")
    s.add_argument("--model", help="model.json (starts a run)")
    s.add_argument(
        "--signal", action="append", help="channel of REFERENCE or of the --response file"
    )
    s.add_argument("--response", help="the controller's response to the latest drive")
    s.add_argument("--status", action="store_true", help="print the run's history")
    s.add_argument(
        "--accept-delay-change",
        action="store_true",
        help="take a response whose delay moved by more than one sample",
    )
    s.add_argument(
        "--format",
        choices=("drv", "rsp", "tim", "csv", "npz"),
        default=None,
        help="drive format (default: the reference's: .rsp/.tim -> drv)",
    )
    s.add_argument(
        "--target-fit",
        type=_options.rule("--target-fit", _checks.target_fit, float),
        default=None,
        help="done at this fit, %% (default 99.5)",
    )
    s.add_argument(
        "--max-rms-error",
        type=num("--max-rms-error", **positive),
        default=None,
        help="... and at most this rms error, %% of the reference's rms",
    )
    s.add_argument(
        "--psd-tolerance-db",
        type=num("--psd-tolerance-db", **positive),
        default=None,
        help="... and at most this 1/3-octave PSD deviation, dB",
    )
    s.add_argument(
        "--damage-ratio",
        type=_options.pair("--damage-ratio", "", lo=0.0),
        default=None,
        help="... and every pseudo-damage ratio in LO:HI",
    )
    s.add_argument(
        "--psd-band",
        type=_options.pair("--psd-band", "Hz", lo=0.0),
        default=None,
        help="band of the PSD deviation, LO:HI Hz (default: 99 %% of the "
        "reference's energy, within the trusted band)",
    )
    s.add_argument(
        "--max-plays",
        type=count("--max-plays", 1, _checks.MAX_ITERATIONS),
        default=None,
        help="end the run after this many plays (default 6)",
    )
    s.add_argument(
        "--window",
        type=_options.pair("--window", "s", lo=0.0),
        action="append",
        default=None,
        help="correct only inside T0:T1, s (repeatable)",
    )
    s.add_argument(
        "--first-play-level",
        type=num("--first-play-level", lo=0.0, lo_open=True, hi=1.0),
        default=None,
        help="level of drive-0, in (0, 1] (default 1)",
    )
    s.add_argument(
        "--stroke-mm",
        type=num("--stroke-mm", **positive),
        default=None,
        help="drive stroke limit, total, mm (default 250)",
    )
    s.add_argument(
        "--velocity-mm-s",
        type=num("--velocity-mm-s", **positive),
        default=None,
        help="drive velocity limit, mm/s (default 9000)",
    )
    s.add_argument(
        "--acceleration-mm-s2",
        type=num("--acceleration-mm-s2", **positive),
        default=None,
        help="drive acceleration limit, mm/s^2 (default 1e7)",
    )
    s.add_argument("--report", help="report directory, rewritten at every step")
    s.set_defaults(func=cmd_iterate)

    for module in _PLUGINS:  # commands that live in their own module
        importlib.import_module(module).add_parser(sub)
    return p


def _run(argv: Sequence[str] | None) -> int:
    _state["rig"] = False
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # argparse: --help/--version (0) or usage error (2)
        return exc.code if isinstance(exc.code, int) else EXIT_INPUT
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            rc = int(args.func(args) or 0)
        for w in caught:  # after success only: an error is one line, whatever warned
            print(f"ilcrig: warning: {' '.join(str(w.message).split())}", file=sys.stderr)
        return rc
    except (RigError, TimeoutError) as exc:
        _err(str(exc))
        return EXIT_RIG
    except (InputError, ConvergenceError, ValueError) as exc:
        _err(str(exc))
        return EXIT_INPUT
    except OSError as exc:
        _err(f"{exc.filename}: {exc.strerror or exc}" if exc.filename else str(exc))
        return EXIT_INPUT
    except MemoryError:
        _err("out of memory: the input is too large for this machine")
        return EXIT_INPUT
    except Exception as exc:  # the last line of defence: one line, never a traceback
        if os.environ.get("ILCRIG_TRACEBACK"):
            raise
        _err(
            f"internal error ({type(exc).__name__}: {exc}); please report it with the command "
            "line (ILCRIG_TRACEBACK=1 shows the traceback)"
        )
        return EXIT_BUG


def main(argv: Sequence[str] | None = None) -> int:
    """Run ``ilcrig``; return the exit code.

    The Ctrl-C handler is installed first (before numpy and the rest are
    imported): from then on Ctrl-C is exit 130 with one line. Called as the
    program (`argv` None) it stays installed until the process exits; an
    in-process call with `argv` puts the previous handler back.

    Parameters
    ----------
    argv : sequence of str, optional
        The arguments (default ``sys.argv[1:]``).

    Returns
    -------
    int
        0 success, 2 usage or input error, 3 rig or capture failure, 130 Ctrl-C
        (1 only for an internal error, a bug).
    """
    try:
        _sigint.install()
        return _run(argv)
    except KeyboardInterrupt:
        rig = _state["rig"]
        confirmed = getattr(rig, "stop_confirmed", None)
        stopped = (
            ""
            if not rig or confirmed is None
            else "the target was stopped and "
            if confirmed
            else "STOP was sent but the target did not confirm it; check the rig, and "
        )
        print(f"ilcrig: interrupted; {stopped}no output was written", file=sys.stderr, flush=True)
        return EXIT_INTERRUPT
    finally:
        if argv is None:  # the process: only its exit is left
            _sigint.ignore()
        else:  # an in-process call: put the caller's handler back
            _sigint.uninstall()


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
