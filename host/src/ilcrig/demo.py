"""``ilcrig demo``: the paper's experiment on the virtual rig, over vcan.

For each configuration -- the default rig (``hil/plants/default.ini``) with
the reference set's multisine, pink noise and road, and the rig with the
specimen damper (``hil/plants/damper.ini``) with pink noise -- it starts
``rigtarget --free-run`` on vcan0 (its own node id), identifies an ARX model
from the built-in multisine played on it, then runs ``correct``: 3 model
iterations (the paper) and up to 3 rig iterations (beyond the paper). It
prints one row per play, then the tables next to the paper's, and writes a
report directory with the plots.

Then the four-poster part, on the target too: ``rigtarget --free-run
--plant hil/plants/four-poster.ini`` (the reference plant's 7-DOF car on four
platens, 500 Hz, protocol 3) on vcan0, node 3. Its 4-drive / 4-spindle-
acceleration model is identified from the orthogonal multisines played on the
four axes together (4 experiments of 3 periods of 4 s, not the built-in 10 s:
on the reference plant the shorter play corrects as well; scaled, as ``identify
--axes`` does, within 80 % of the rig's warp limit), and the road and pink
spindle-acceleration targets (:func:`ilcrig._fourposter.targets`) are
corrected twice, 3 model iterations then rig 0 .. rig 3: by MIMO ILC and by
per-channel single-axis ILC, with the same plays (per-channel adds about 50 s
to the part's 2.5 min in the VM, so both run). Each target is played at the
level whose drive, corrected on the model, twists the platens within 80 % of
the rig's warp limit (``LIMIT_WARP``, four-poster.ini's ``limits.warp_mm``):
at full level the road's drive twists them about 55 mm and the pink's about
140 mm. Every drive is checked against the rig's limits before it is played.
It prints every channel's fit per play and the worst channel of each; the
last MIMO rig play goes to the report (one section per target and channel).
MIMO below 99 % on a channel by rig 3 fails the demo.

Where the kernel has no vcan it runs both parts inside ``hil/with-vcan``
(a VM; ``ILCRIG_IN_VM=1`` is set there) and makes the tables and plots back
outside, where Python is fast: the VM stage saves its results (the arrays in
npz, the rest, the four-poster's table text and verdict among it, as JSON) to a
file in the checkout's ``build/`` directory, and the report's sections are
rebuilt from it.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import subprocess
import sys
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ilcrig import _checks, _files, _options, paper, signals, workflow
from ilcrig.errors import IlcrigError, RigError

__all__ = ["CONFIGS", "add_parser", "experiment", "four_poster", "run", "tables"]

CONFIGS = (
    ("default", "default.ini", ("multisine", "pink", "road")),
    ("damper", "damper.ini", ("pink",)),
)


def _plant_dir() -> Path:
    return (_files.checkout() or Path.cwd()) / "hil" / "plants"


def _row(rec: workflow.PlayRecord, label: str) -> None:
    print(f"{label:>18} | {rec.index:>9} | {rec.source:>6} | {rec.fit:9.3f}", flush=True)


def experiment(
    duration_s: float, target: str | None, channel: str = "vcan0"
) -> list[dict[str, Any]]:
    """Run every configuration on `channel`; return JSON/npz-ready sections.

    Parameters
    ----------
    duration_s : float
        Length of each reference, s.
    target : str or None
        The rigtarget executable (None: :func:`ilcrig.targets.find_target`).
    channel : str, optional
        SocketCAN channel.

    Returns
    -------
    list of dict
        One per (configuration, reference): name, model description,
        reference and plays (source, index, drive, response, fit, rms error).
    """
    from ilcrig import session, targets

    out: list[dict[str, Any]] = []
    refs = signals.reference_set(duration_s=duration_s)
    for node, (cname, plant, keys) in enumerate(CONFIGS, start=1):
        pfile = _plant_dir() / plant
        print(
            f"\n== rig '{cname}': rigtarget --free-run --plant {pfile} on {channel} node {node}",
            flush=True,
        )
        with (
            targets.TargetProcess(channel, node=node, plant=pfile, target=target),
            session.Rig.open("socketcan", channel, node=node) as rig,
        ):
            t0 = time.monotonic()
            u, _ = workflow.identification_stimulus(rig.rate_hz, 20.0)
            y = rig.play(u)
            model = workflow.fit_model(u, y, rig.rate_hz)
            desc = workflow.describe(model)
            print(f"identified in {time.monotonic() - t0:.1f} s: {desc}", flush=True)
            print(
                f"{'reference':>18} | {'iteration':>9} | {'source':>6} | {'fit %':>9}",
                flush=True,
            )
            limits = workflow.rig_limits(rig)
            for key in keys:
                label = key if cname == "default" else f"{key}, {cname}"

                def row(rec: workflow.PlayRecord, label: str = label) -> None:
                    _row(rec, label)

                try:
                    res = workflow.run_correction(
                        refs[key], model, rig, label=label, limits=limits, after_play=row
                    )
                    plays, note = [vars(p) for p in res.plays()], desc
                except (RigError, ValueError) as exc:  # refused play or drive: say so, go on
                    print(f"{label}: {exc}", flush=True)
                    plays, note = [], f"{desc}; FAILED: {exc}"
                out.append(
                    {
                        "name": label,
                        "reference_key": key,
                        "config": cname,
                        "note": note,
                        "reference": refs[key],
                        "rate_hz": rig.rate_hz,
                        "plays": plays,
                    }
                )
    return out


#: The four-poster part: its plant file, node and identification period, s.
FOUR_POSTER = ("four-poster.ini", 3, 4.0)


def _fp_row(lines: list[str], key: str, how: str) -> Callable[[Any], None]:
    def row(p: Any) -> None:
        line = (
            f"{key:>6} | {how:>11} | {p.source:>5} {p.index} | "
            + " ".join(f"{f:8.3f}" for f in p.fits)
            + f" | {p.worst:8.3f}"
        )
        lines.append(line)
        print(line, flush=True)

    return row


def four_poster(duration_s: float, target: str | None, channel: str = "vcan0") -> dict[str, Any]:
    """The four-poster part on the target (see the module documentation), printing as it goes.

    Parameters
    ----------
    duration_s : float
        Length of each target, s.
    target : str or None
        The rigtarget executable (None: :func:`ilcrig.targets.find_target`).
    channel : str, optional
        SocketCAN channel.

    Returns
    -------
    dict
        JSON/npz-ready: ``text`` (the table: one row per target, correction
        and play, fits per channel, %), ``ok`` (MIMO reached 99 % on every
        channel by rig 3 on every target), ``failure`` (why not, or "") and
        ``sections`` (the last MIMO rig play, one per target and channel, as
        :func:`experiment`'s sections, with ``unit``).
    """
    from ilcrig import _fourposter as fp
    from ilcrig import multiaxis, session, targets

    plant, node, period = FOUR_POSTER
    pfile = _plant_dir() / plant
    t0 = time.monotonic()
    print(
        f"\n== four-poster (7-DOF car on four platens): rigtarget --free-run --plant {pfile} "
        f"on {channel} node {node}",
        flush=True,
    )
    lines: list[str] = []
    sections: list[dict[str, Any]] = []
    summary: list[str] = []
    failure = ""
    try:
        with (
            targets.TargetProcess(channel, node=node, plant=pfile, target=target),
            session.Rig.open("socketcan", channel, node=node) as rig,
        ):
            rate, axes = rig.rate_hz, rig.axes
            inputs = multiaxis.rig_inputs(axes)
            outputs = multiaxis.rig_outputs(axes, "accel")
            limits = multiaxis.rig_limits(rig, inputs)  # with the warp limit
            on_rig = multiaxis.rig_plant(rig, outputs)

            def play(u: Any) -> Any:  # per-channel ILC checks no limits of its own
                limits.check(u, rate)
                return on_rig(u)

            # identify_rig's steps, with the shorter period and the multisines
            # within 80 % of the warp limit, as `identify --axes`
            u, _ = multiaxis.identification_drives(axes, rate, period_s=period)
            u, scale = multiaxis.within_differential(u, limits)
            model = multiaxis.identify(
                u, play(u), rate, period_s=period, inputs=inputs, outputs=outputs
            )
            print(
                f"identified in {time.monotonic() - t0:.1f} s (multisines at {scale:.2f} of "
                f"their level): {model.describe()}",
                flush=True,
            )
            head = (
                f"{'target':>6} | {'correction':>11} | {'play':>7} | "
                + " ".join(f"{o:>8}" for o in outputs)
                + " |    worst"
            )
            refs = fp.targets(rate, duration_s)
            # each target at the level whose drive (corrected on the model)
            # twists the platens within 80 % of the warp limit
            per_axis = dataclasses.replace(limits, differential=())
            levels = {
                key: multiaxis.within_differential(
                    multiaxis.run_correction(ref, model, None, limits=per_axis).drive, limits
                )[1]
                for key, ref in refs.items()
            }
            warp = ", ".join(f"{d.name} {d.max_mm:g} mm" for d in limits.differential)
            lines += [
                f"four-poster on the target ({rate:g} Hz; axis1..4 = fl fr rl rr): spindle "
                f"accelerations, fit % per channel ({model.describe()})",
                "targets at "
                + ", ".join(f"{k} {v:.3f}" for k, v in levels.items())
                + f" of their level (within 80 % of the rig's limits: {warp or 'none'})",
                head,
            ]
            for line in lines[-3:]:
                print(line, flush=True)
            for key, ref in refs.items():
                ref = levels[key] * ref
                worst = {}
                for how in ("mimo", "per-channel"):
                    t1 = time.monotonic()
                    row = _fp_row(lines, key, how)
                    if how == "mimo":
                        res = multiaxis.run_correction(
                            ref, model, play, limits=limits, after_play=row
                        )
                        sections += [  # the last rig play of each channel: the plots are slow
                            _section_dict(sec, key, sec.plays[-1:])
                            for sec in res.report_sections(f"four-poster {key}", sources=("rig",))
                        ]
                    else:
                        res = multiaxis.run_per_channel(ref, model, play, after_play=row)
                    rig_plays = [p for p in res.plays if p.source == "rig"][:4]
                    worst[how] = max(p.worst for p in rig_plays)
                    print(f"{key}, {how}: {time.monotonic() - t1:.0f} s", flush=True)
                if worst["mimo"] < 99.0:
                    failure = "MIMO below 99 % by rig 3"
                summary.append(
                    f"{key}: worst channel by rig 3 (best play), mimo {worst['mimo']:.3f} %, "
                    f"per-channel {worst['per-channel']:.3f} % "
                    f"(per-channel - mimo {worst['per-channel'] - worst['mimo']:+.3f})"
                )
    except IlcrigError as exc:  # a refused play, a fault, no target: say so
        failure = f"FAILED: {exc}"
        summary.append(f"four-poster: {failure}")
    summary.append(f"four-poster part: {time.monotonic() - t0:.0f} s")
    for line in summary:
        print(line, flush=True)
    return {
        "text": "\n".join(lines + summary) + "\n",
        "ok": not failure,
        "failure": failure,
        "sections": sections,
    }


def _section_dict(sec: Any, key: str, plays: Sequence[Any]) -> dict[str, Any]:
    """A report section of the four-poster as :func:`experiment`'s sections are."""
    return {
        "name": sec.name,
        "reference_key": key,
        "config": "four-poster",
        "note": sec.note,
        "reference": sec.reference,
        "rate_hz": sec.rate_hz,
        "unit": sec.unit,
        "plays": [vars(p) for p in plays],
    }


_ARRAYS = ("drive", "response")


def _save(results: dict[str, Any], path: Path) -> None:
    """Write :func:`_stage`'s results: the arrays as npz members, the rest as JSON."""
    arrays: dict[str, np.ndarray] = {}

    def flat(sections: list[dict[str, Any]], tag: str) -> list[dict[str, Any]]:
        meta = []
        for i, s in enumerate(sections):
            arrays[f"{tag}{i}_reference"] = s["reference"]
            plays = []
            for j, p in enumerate(s["plays"]):
                for a in _ARRAYS:
                    arrays[f"{tag}{i}_p{j}_{a}"] = p[a]
                plays.append({k: v for k, v in p.items() if k not in _ARRAYS})
            meta.append(
                {k: v for k, v in s.items() if k not in ("reference", "plays")} | {"plays": plays}
            )
        return meta

    fp = results["four_poster"]
    meta = {
        "experiments": flat(results["experiments"], "s"),
        "four_poster": {k: v for k, v in fp.items() if k != "sections"}
        | {"sections": flat(fp["sections"], "f")},
    }
    arrays["meta_json"] = np.array(json.dumps(meta))
    with _files.atomic_output(path, "wb") as f:
        np.savez(f, **arrays)  # type: ignore[arg-type]


def _load(path: Path) -> dict[str, Any]:
    """Read what :func:`_save` wrote."""
    with np.load(path, allow_pickle=False) as z:
        meta: dict[str, Any] = json.loads(str(z["meta_json"]))
        for sections, tag in (
            (meta["experiments"], "s"),
            (meta["four_poster"]["sections"], "f"),
        ):
            for i, s in enumerate(sections):
                s["reference"] = z[f"{tag}{i}_reference"]
                for j, p in enumerate(s["plays"]):
                    for a in _ARRAYS:
                        p[a] = z[f"{tag}{i}_p{j}_{a}"]
    return meta


def _stage(duration_s: float, target: str | None) -> dict[str, Any]:
    """The rig work (where vcan is): the single-axis experiments, then the four-poster."""
    return {
        "experiments": experiment(duration_s, target),
        "four_poster": four_poster(duration_s, target),
    }


def tables(sections: list[dict[str, Any]]) -> str:
    """The paper-shaped tables: iteration, source, our fit, the paper's fit.

    Parameters
    ----------
    sections : list of dict
        As :func:`experiment` returns them.

    Returns
    -------
    str
        The tables and a summary, one line per play.
    """
    lines = []
    for s in sections:
        lines.append(f"{s['name']}  ({s['note']})")
        lines.append(
            f"  {'iteration':>9} | {'source':>6} | {'ilcrig fit %':>12} | {'paper fit %':>11}"
        )
        for p in s["plays"]:
            pf = paper.fit(s["name"], p["source"], p["index"])
            ps = f"{pf:11.3f}" if pf is not None else f"{'-':>11}"
            lines.append(f"  {p['index']:>9} | {p['source']:>6} | {p['fit']:12.3f} | {ps}")
        lines.append("")
    summary = [
        "summary: reference          | uncorrected | model after 3 | rig 0 (paper's "
        "'corrected') | best rig"
    ]
    for s in sections:
        m = [p["fit"] for p in s["plays"] if p["source"] == "model"]
        r = [p["fit"] for p in s["plays"] if p["source"] == "rig"]
        if not m or not r:
            summary.append(f"         {s['name']:<18} | failed: {s['note']}")
            continue
        summary.append(
            f"         {s['name']:<18} | {m[0]:11.3f} | {m[-1]:13.3f} | "
            f"{r[0]:26.3f} | {max(r):8.3f}"
        )
    return "\n".join(lines + summary) + "\n"


def _sections(sections: list[dict[str, Any]]) -> list[Any]:
    """The report sections of :func:`experiment`'s (or the four-poster's) sections."""
    from ilcrig import report

    return [
        report.Section(
            s["name"],
            s["reference"],
            s["rate_hz"],
            [workflow.PlayRecord(**p) for p in s["plays"]],
            s["note"],
            unit=s.get("unit", "mm"),
        )
        for s in sections
        if s["plays"]
    ]


def _report(sections: list[dict[str, Any]], directory: Path, text: str) -> None:
    from ilcrig import report

    report.write_report(
        directory,
        _sections(sections),
        title="ilcrig demo: the paper's experiment on the virtual rig",
        preamble=text,
    )


def add_parser(sub: Any) -> None:
    """Add the ``demo`` subcommand to the ``ilcrig`` parser's subparsers.

    Parameters
    ----------
    sub : argparse._SubParsersAction
        The subparsers of ``ilcrig`` (:func:`ilcrig.cli.build_parser`).
    """
    s = sub.add_parser("demo", help="the paper's experiment on the virtual rig (vcan)")
    s.add_argument(
        "--report",
        default=None,
        help="report directory (default demo-report); an existing one is replaced only if "
        "ilcrig wrote it",
    )
    s.add_argument(
        "--duration",
        type=_options.number("--duration", lo=0.0, lo_open=True),
        default=20.0,
        help="reference length, s (20)",
    )
    s.add_argument("--target", help="rigtarget executable (default: the checkout's build/)")
    s.add_argument("--with-vcan", help="hil/with-vcan (default: the checkout's)")
    s.add_argument("--results", help=argparse.SUPPRESS)  # internal: VM stage writes here
    s.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Entry of ``ilcrig demo`` (see the module documentation).

    Parameters
    ----------
    args : argparse.Namespace
        The parsed options of :func:`add_parser`.

    Returns
    -------
    int
        Exit status: 0, or 3 when an experiment failed.
    """
    from ilcrig import session, targets

    t0 = time.monotonic()
    if args.results:  # the VM stage
        _save(_stage(args.duration, args.target), Path(args.results))
        return 0
    report_dir = Path(args.report or "demo-report")
    _checks.n_samples(1000.0, args.duration, rate_name="1000 Hz", duration_name="--duration")
    _files.check_output_dir(report_dir, "report")  # before the rig work, not after
    if session.vcan_available("vcan0"):
        results = _stage(args.duration, args.target)
    elif os.environ.get("ILCRIG_IN_VM"):
        raise RigError("vcan0 is not available, even inside hil/with-vcan")
    else:
        wv = targets.find_with_vcan(args.with_vcan)
        root = _files.checkout() or Path.cwd()
        path = (
            root / "build" if (root / "build").is_dir() else root
        ) / f".demo-results-{os.getpid()}.npz"
        cmd = [
            str(wv),
            "--timeout",
            "3600",
            sys.executable,
            "-m",
            "ilcrig",
            "demo",
            "--results",
            str(path),
            "--duration",
            str(args.duration),
        ]
        if args.target:
            cmd += ["--target", str(Path(args.target).resolve())]
        print(f"demo: this kernel has no vcan; running the rig part inside {wv}", flush=True)
        try:
            rc = subprocess.call(cmd)
            if rc != 0:
                return 130 if rc in (130, 128 + 2) else 3
            results = _load(path)
        finally:
            path.unlink(missing_ok=True)
    sections, fp = results["experiments"], results["four_poster"]
    text = tables(sections)
    print("\n" + text, end="", flush=True)
    _report(sections + fp["sections"], report_dir, text + "\n" + fp["text"])
    print(
        f"demo: report with plots in {report_dir}/ (index.html, README.md); "
        f"{time.monotonic() - t0:.0f} s in all",
        flush=True,
    )
    failed = [s["name"] for s in sections if not s["plays"]]
    if not fp["ok"]:
        failed.append(f"four-poster ({fp['failure']})")
    if failed:
        print(
            f"ilcrig demo: error: {len(failed)} of {len(sections) + 1} experiments failed "
            f"({', '.join(failed)}); see the table above",
            file=sys.stderr,
            flush=True,
        )
        return 3
    return 0
