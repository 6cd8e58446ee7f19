"""Play throughput over vcan against the raw vcan frame rate, in one run (figures only).

Run under hil/with-vcan (bench/target-bench does):
    hil/with-vcan .venv/bin/python bench/target_throughput.py [N [ROUNDS]]

1. Raw rate: `cangen -g 0 -p 10 -L 8` (no gap, waiting on a full queue,
   8-byte frames) into vcan0 for 10 s, counted by `candump` on the same bus
   (into a file): frames/s.
2. A free-run play of N samples (default 20,000) with ilcrig's own session
   (`ilcrig.session.Rig.play`, the path `ilcrig play` and `correct` take) on
   `build/rigtarget --free-run` with its defaults: the host sends N drive
   samples and receives N response samples, two per frame each way; samples/s
   each way = N / time, from the play's call to its return (ARM, preload,
   stream, DONE, STOP). Also the user and system CPU the host (this process)
   and the target took during the play (/proc/PID/stat): which side, and
   whether the kernel, bounds it.

ROUNDS (default 5) plays, each between two raw counts: raw, play, raw, play,
..., raw. A round's figure is its play's samples/s / (2 x the mean of the raw
rates just before and just after it), the share of the raw frame rate a play
uses in each direction (goal >= 0.5, moonshot 0.8); the result is the median
of the rounds. The raw rate swings with the machine's other work (16 k to
31 k frames/s minutes apart on the 2-core machine) far more than a play does,
so one play against one count says little; every round is printed.
"""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
import time

import numpy as np

from ilcrig import session, targets


def raw_frames_per_s(channel: str = "vcan0", seconds: float = 10.0) -> float:
    # candump writes to a file: a pipe read only at the end fills after ~1,600
    # lines, blocks candump, and its socket then drops the rest (this measured
    # 149 frames/s); cangen polls on ENOBUFS (-p) instead of exiting on it.
    with tempfile.TemporaryFile("w+") as log:
        dump = subprocess.Popen(["candump", "-r", str(4 << 20), channel], stdout=log)
        time.sleep(0.5)
        gen = subprocess.Popen(["cangen", channel, "-g", "0", "-p", "10", "-L", "8", "-I", "7F0"],
                               stderr=subprocess.DEVNULL)
        t0 = time.monotonic()
        time.sleep(seconds)
        gen.terminate()
        dt = time.monotonic() - t0
        gen.wait()
        time.sleep(0.5)
        dump.terminate()
        dump.wait()
        log.seek(0)
        return sum(1 for _ in log) / dt


def cpu_s(pid: int) -> tuple[float, float]:
    """User and system CPU seconds of process `pid` so far (/proc/PID/stat)."""
    with open(f"/proc/{pid}/stat") as f:
        fields = f.read().rsplit(")", 1)[1].split()
    tick = os.sysconf("SC_CLK_TCK")
    return int(fields[11]) / tick, int(fields[12]) / tick


def play_samples_per_s(n: int, channel: str = "vcan0") -> tuple[float, float, list[float]]:
    drive = 5.0 * np.sin(2 * np.pi * 2.0 * np.arange(n) / 1000.0)
    with targets.TargetProcess(channel, node=9) as target, session.Rig.open(
            "socketcan", channel, node=9) as rig:
        rig.play(drive[:2000])  # warm up: imports, first ARM
        host0, target0 = cpu_s(os.getpid()), cpu_s(target.proc.pid)
        t0 = time.monotonic()
        y = rig.play(drive)
        dt = time.monotonic() - t0
        host1, target1 = cpu_s(os.getpid()), cpu_s(target.proc.pid)
    assert y.size == n
    cpu = [b - a for a, b in zip((*host0, *target0), (*host1, *target1))]
    return n / dt, dt, cpu


def main() -> int:
    n = int(sys.argv[1]) if len(sys.argv) > 1 else 20000
    rounds = int(sys.argv[2]) if len(sys.argv) > 2 else 5
    raws = [raw_frames_per_s()]
    ratios = []
    for r in range(1, rounds + 1):
        rate, dt, cpu = play_samples_per_s(n)
        raws.append(raw_frames_per_s())
        raw = (raws[-2] + raws[-1]) / 2.0
        ratios.append(rate / (2 * raw))
        print(f"round {r}: raw {raws[-2]:.0f} / {raws[-1]:.0f} frames/s (mean {raw:.0f}); play of "
              f"{n} samples in {dt:.2f} s, {rate:.0f} samples/s each way; CPU (user + system) "
              f"host {cpu[0]:.2f} + {cpu[1]:.2f} s, target {cpu[2]:.2f} + {cpu[3]:.2f} s on "
              f"{os.cpu_count()} CPUs; share {ratios[-1]:.2f}", flush=True)
    print("raw vcan: cangen -g 0 -p 10 -L 8 counted by candump over 10 s, between the plays")
    print(f"share of the raw rate: samples/s / (2 x raw frames/s), median of {rounds} rounds = "
          f"{float(np.median(ratios)):.2f} (rounds {' '.join(f'{x:.2f}' for x in ratios)}; "
          "goal >= 0.5, moonshot 0.8)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
