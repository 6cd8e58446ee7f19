"""Play throughput over vcan against the raw vcan frame rate, in one run (figures only).

Run under hil/with-vcan (bench/target-bench does):
    hil/with-vcan .venv/bin/python bench/target_throughput.py [N]

1. Raw rate: `cangen -g 0 -p 10 -L 8` (no gap, waiting on a full queue,
   8-byte frames) into vcan0 for 10 s, counted by `candump` on the same bus
   (into a file): frames/s, just before and just after the play (their mean).
2. A free-run play of N samples (default 20,000) with ilcrig's own session
   (`ilcrig.session.Rig.play`, the path `ilcrig play` and `correct` take) on
   `build/rigtarget --free-run` with its defaults: the host sends N drive
   samples and receives N response samples, two per frame each way; samples/s
   each way = N / time. Also the user and system CPU the host (this process)
   and the target took during the play (/proc/PID/stat): which side, and
   whether the kernel, bounds it.

The figure: samples/s / (2 x raw frames/s), the share of the raw frame rate a
play uses in each direction (goal >= 0.5, moonshot 0.8).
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
    # The raw rate swings with the machine's other work (11 k to 17 k frames/s
    # minutes apart) far more than a play does: measured just before and just
    # after the play, and the mean of the two taken.
    raw_before = raw_frames_per_s()
    rate, dt, cpu = play_samples_per_s(n)
    raw_after = raw_frames_per_s()
    raw = (raw_before + raw_after) / 2.0
    print(f"raw vcan (cangen -g 0 -p 10 -L 8, counted by candump, 10 s): {raw_before:.0f} frames/s "
          f"before the play, {raw_after:.0f} after, mean {raw:.0f}")
    print(f"free-run play, {n} samples in {dt:.2f} s: {rate:.0f} samples/s each way "
          f"({rate / 2:.0f} drive + {rate / 2:.0f} response frames/s)")
    print(f"CPU during the play, s (user + system): host {cpu[0]:.2f} + {cpu[1]:.2f}, "
          f"target {cpu[2]:.2f} + {cpu[3]:.2f}, over {dt:.2f} s on "
          f"{os.cpu_count()} CPUs")
    print(f"share of the raw rate: samples/s / (2 x raw frames/s) = {rate / (2 * raw):.2f} "
          "(goal >= 0.5, moonshot 0.8)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
