"""Ctrl-C at any moment: exit 130, one line on stderr, no output file.

Each test runs the command in a subprocess and sends it SIGINT: while it
imports numpy (start-up: the handler is installed before the heavy
imports), in the middle of a long off-line correction, while the outputs are
being staged (the report's figures), and twice in a row.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from ilcrig import arx, io

RATE = 1000.0
#: Runs the command; before a module named in ILCRIG_TEST_SLOW_IMPORT is
#: imported it prints "importing <module>" and waits ILCRIG_TEST_SLOW_S
#: seconds, so that the test can interrupt exactly there.
WRAPPER = """
import os, sys, time
slow = os.environ["ILCRIG_TEST_SLOW_IMPORT"]
class Slow:
    def find_spec(self, name, path=None, target=None):
        if name == slow:
            sys.meta_path.remove(self)
            print("importing " + name, flush=True)
            time.sleep(float(os.environ["ILCRIG_TEST_SLOW_S"]))
        return None
if slow:
    sys.meta_path.insert(0, Slow())
from ilcrig.cli import main
sys.exit(main())
"""


@pytest.fixture
def ws(tmp_path):
    x = 3 * np.sin(2 * np.pi * 2 * np.arange(int(60 * RATE)) / RATE)
    io.write_signal(tmp_path / "ref.csv", x, RATE)  # 60 s: 200 model iterations take a while
    model = arx.ArxModel(a=[1.0, -0.5], b=[0.5], nk=1, rate_hz=RATE)
    (tmp_path / "m.json").write_text(json.dumps(model.to_dict()))
    return tmp_path


def _interactive() -> None:
    """The child starts as a command typed at a terminal: SIGINT at its default.

    A test suite run in the background (`make test &`, some CI runners) is
    started with SIGINT ignored, which its children inherit; ilcrig rightly
    keeps an ignored SIGINT ignored (test_an_ignored_sigint_stays_ignored)."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def _start(ws: Path, argv: list[str], slow: str = "",
           sigint: object = _interactive, slow_s: float = 30.0) -> subprocess.Popen:
    env = dict(os.environ, ILCRIG_TEST_SLOW_IMPORT=slow, ILCRIG_TEST_SLOW_S=str(slow_s),
               PYTHONUNBUFFERED="1")
    return subprocess.Popen([sys.executable, "-c", WRAPPER, *argv], cwd=ws, env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            preexec_fn=sigint)


def _wait_for(p: subprocess.Popen, text: str, timeout: float = 60.0) -> None:
    t0 = time.monotonic()
    for line in p.stdout:
        if text in line:
            return
        assert time.monotonic() - t0 < timeout, f"no {text!r} within {timeout} s"
    pytest.fail(f"the command ended before printing {text!r}: {p.stderr.read()}")


def _interrupted(p: subprocess.Popen, ws: Path, times: int = 1) -> None:
    for _ in range(times):
        p.send_signal(signal.SIGINT)
        time.sleep(0.05)
    out, err = p.communicate(timeout=60)
    assert p.returncode == 130, (p.returncode, err)
    assert err.count("\n") == 1, err
    assert err.startswith("ilcrig: interrupted; no output was written"), err
    assert sorted(os.listdir(ws)) == ["m.json", "ref.csv"]  # no output, no temporary


CORRECT = ["correct", "ref.csv", "--model", "m.json", "--offline", "-o", "d.csv",
           "--summary", "s.json"]


def test_ctrl_c_during_start_up(ws):
    p = _start(ws, CORRECT, slow="numpy")
    _wait_for(p, "importing numpy")
    _interrupted(p, ws)


def test_ctrl_c_in_a_long_off_line_correction_twice(ws):
    p = _start(ws, [*CORRECT, "--model-iterations", "200"])
    _wait_for(p, "|  model |")  # the first play is done; the iterations run
    _interrupted(p, ws, times=2)


def test_ctrl_c_while_the_outputs_are_staged(ws):
    io.write_signal(ws / "ref.csv", 3 * np.sin(np.arange(2000) / 30.0), RATE)  # 2 s is enough
    p = _start(ws, [*CORRECT, "--model-iterations", "0", "--report", "rep"], slow="matplotlib")
    _wait_for(p, "importing matplotlib")  # drive and summary staged, the report's first figure
    _interrupted(p, ws)


def test_an_ignored_sigint_stays_ignored(ws):
    """Started with SIGINT ignored (nohup, a background job), ilcrig keeps it so.

    The signal arrives during a 3 s pause in numpy's import (where ilcrig's own
    handler would already be in place); the command then runs to the end of a
    2 s correction."""
    io.write_signal(ws / "ref.csv", 3 * np.sin(np.arange(2000) / 30.0), RATE)
    p = _start(ws, CORRECT, slow="numpy", slow_s=3.0,
               sigint=lambda: signal.signal(signal.SIGINT, signal.SIG_IGN))
    _wait_for(p, "importing numpy")
    p.send_signal(signal.SIGINT)
    out, err = p.communicate(timeout=120)
    assert p.returncode == 0, err
    assert (ws / "d.csv").is_file()
