"""Writes the standard reference set (ilcrig.signals.reference_set: multisine,
pink, road; 20 s, seed 0) at 250, 1000 and 5000 Hz, or at the RATEs given, as
DIR/<name>_<rate>.txt (one sample in mm per line, 17 significant digits) for
tests/ref/ref_vs_core and ref_coupled (the four-poster's 500 Hz).

usage: python standard_set.py DIR [RATE ...]
"""

import pathlib
import sys

import numpy as np

from ilcrig import signals


def main() -> int:
    out = pathlib.Path(sys.argv[1])
    out.mkdir(parents=True, exist_ok=True)
    for rate in [int(r) for r in sys.argv[2:]] or (250, 1000, 5000):
        for name, x in signals.reference_set(rate_hz=rate, duration_s=20, seed=0).items():
            np.savetxt(out / f"{name}_{rate}.txt", x, fmt="%.17g")
    return 0


if __name__ == "__main__":
    sys.exit(main())
