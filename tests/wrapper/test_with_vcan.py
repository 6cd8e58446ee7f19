"""Behaviour of hil/with-vcan itself (each test boots the VM where the kernel needs it)."""

import os
import shutil
import subprocess
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
WITH_VCAN = ROOT / "hil" / "with-vcan"


def run(args, cwd=None, timeout=300):
    return subprocess.run([str(WITH_VCAN), *args], cwd=cwd, capture_output=True,
                          text=True, timeout=timeout)


#: An unlinked temporary file truncated in the guest's /tmp (tempfile does it).
UNLINKED_TMP = ("import tempfile; f = tempfile.TemporaryFile(); f.write(b'x' * 10); "
                "f.seek(0); f.truncate(); print('truncated')")


def test_status_streams_cwd_paths_with_spaces_and_tmp(tmp_path):
    """One boot (each costs about 30 s on the VM path) checks the working dir, a
    path with spaces both ways, stdout and stderr apart, vcan0 itself, the
    guest's /tmp, the virtualenv's share, and the command's own exit status."""
    # A subdirectory of the checkout whose name has a space, as the working dir.
    sub = ROOT / "build" / "with vcan test"
    sub.mkdir(parents=True, exist_ok=True)
    (sub / "in put.txt").write_text("payload\n")
    try:
        p = run(["sh", "-c", 'cat "in put.txt"; pwd; echo to-stderr >&2; '
                 'candump -n 1 vcan0 & sleep 1; cansend vcan0 123#DEADBEEF; wait; '
                 'awk \'$1 == "venv" { print "venv-mount", $2, $4 }\' /proc/mounts; '
                 f'python3 -c "{UNLINKED_TMP}"; '
                 'echo made > "out put.txt"; exit 7'], cwd=sub)
        assert p.returncode == 7, p.stderr
        lines = p.stdout.splitlines()
        assert lines[0] == "payload"
        assert lines[1] == str(sub)
        assert "123   [4]  DE AD BE EF" in p.stdout
        assert lines[-1] == "truncated", p.stdout
        assert "to-stderr" in p.stderr and "to-stderr" not in p.stdout
        # It says once, on stderr, which path it took.
        assert sum("with-vcan:" in l and ("native" in l or "VM" in l)
                   for l in p.stderr.splitlines()) == 1
        assert (sub / "out put.txt").read_text() == "made\n"
        # On the VM path the checkout's virtualenv has its own read-only,
        # cached share at its real path.
        venv = ROOT / ".venv"
        if "VM" in p.stderr and venv.is_dir():
            mounts = [l.split() for l in lines if l.startswith("venv-mount ")]
            assert len(mounts) == 1, p.stdout
            assert mounts[0][1] == os.path.realpath(venv)
            assert "ro" in mounts[0][2].split(",") and "loose" in mounts[0][2].split(","), mounts
    finally:
        shutil.rmtree(sub)


def test_signal_status():
    """A command killed by a signal: 128 + its number, as a shell reports it (a
    plain exit status is checked above)."""
    p = run(["sh", "-c", "kill -TERM $$"])
    assert p.returncode == 128 + 15


def test_timeout_kills_a_hung_command_and_leaves_nothing(tmp_path):
    # A TMPDIR of its own puts this run's scratch dir (named on the qemu command
    # line) under tmp_path, so only this run's processes are looked for.
    env = {**os.environ, "TMPDIR": str(tmp_path)}
    p = subprocess.run([str(WITH_VCAN), "--timeout", "25", "sleep", "600"], env=env,
                       capture_output=True, text=True, timeout=120)
    assert p.returncode == 124
    assert "timed out" in p.stderr
    left = subprocess.run(["pgrep", "-f", str(tmp_path)], capture_output=True, text=True)
    assert left.stdout.strip() == ""
    assert list(tmp_path.iterdir()) == [], "the scratch dir was left behind"


def test_usage_error_is_exit_2():
    p = run([])
    assert p.returncode == 2 and "usage" in p.stderr
    p = run(["--timeout", "soon", "true"])
    assert p.returncode == 2
