"""Data files of ilcrig: CSV, RPC III (.rsp/.drv/.tim), .npz, and JSON.

The format is chosen by the file's extension:

========================  =====================================================
extension                 format
========================  =====================================================
``.csv``                  text, header ``time_s,<name>_<unit>[,...]``, one row
                          per sample (time in s, uniform spacing)
``.rsp`` ``.drv`` ``.tim``  RPC III time history (binary, see below)
``.npz``                  numpy archive: one 1-D array per channel keyed
                          ``<name>_<unit>``, plus the scalar ``rate_hz``
``.json``                 model and summary files (:func:`read_json`,
                          :func:`write_json`)
========================  =====================================================

Array convention: a channel's samples are a 1-D float64 array of shape
``(n,)`` in the channel's unit (mm for displacement), sampled at ``rate_hz``.

**CSV.** UTF-8, with or without a byte-order mark (as Excel writes it);
``,`` separates fields (standard CSV quoting is understood), spaces around a
field are ignored, line ends may be CRLF. The first column is ``time_s``;
every other column is named ``<name>_<unit>`` and names are unique. Numbers
are decimal (``-1.5``, ``2e-3``; no NaN, infinity, hexadecimal or ``_``).
Times are uniform: every time lies within a quarter of a sample period of
``t0 + i / rate`` (the rate is the least-squares slope, rounded to a whole
number of Hz when every time is within a quarter sample of that grid, or
when within 1e-6). Blank lines may end the file, not separate samples.

**Units.** :func:`read_signal` with ``unit="mm"`` (what every command needs)
accepts a channel in mm as it is, converts ``m``, ``cm``, ``um`` (``µm``)
and ``in`` to mm and says so in :attr:`Channel.conversion`, and refuses any
other unit or none (``force_N``, ``velocity_mm_s``, ``drive``).

RPC III layout (MTS RPC III, as nCode and MTS write it): a header of 512-byte
blocks, each holding four 128-byte records of a 32-byte keyword and a 96-byte
value (ASCII, NUL-padded); the first three records are ``FORMAT``,
``NUM_HEADER_BLOCKS`` and ``NUM_PARAMS``. The data follow the header in
groups: for each group, ``PTS_PER_GROUP`` points of channel 1, then of channel
2, and so on. The number of points is ``FRAMES * PTS_PER_FRAME`` (plus half a
frame per ``HALF_FRAMES``). Read: ``FORMAT`` ``BINARY`` (taken as little
endian, as every PC-written file is), ``BINARY_IEEE_LITTLE_END`` and
``BINARY_IEEE_BIG_END``; ``DATA_TYPE`` ``SHORT_INTEGER`` (16-bit counts times
``SCALE.CHAN_n``; the default when the keyword is absent) and
``FLOATING_POINT`` (32-bit IEEE). Written: ``BINARY_IEEE_LITTLE_END`` with
either data type. When a signal's length is not a multiple of a usable frame
size the last frame is padded with the last sample and the true length is kept
in the extra keyword ``ILCRIG_NUM_POINTS``, which this reader honours. The
header must agree with itself and with the file: keywords unique, integers
and numbers in plain decimal, ``PTS_PER_GROUP`` a multiple of
``PTS_PER_FRAME``, ``HALF_FRAMES`` 0 or 1, no ``<key>.CHAN_n`` beyond
``CHANNELS``, ``SCALE.CHAN_n`` finite and non-zero, and the data section as
long as the header says (up to one 512-byte block of padding).

**npz.** A zip archive of ``.npy`` members of real numbers (no pickles, no
complex values): 1-D channels of equal length and a single ``rate_hz``; each
member's size must match its header.

Every writer is atomic: it writes a temporary file in the target's directory
and renames it over the target (:func:`os.replace`), so an interrupted or
failed write never leaves a partial file; inside a command's
:func:`ilcrig._files.transaction` all outputs are renamed together. Every
reader error is a :class:`~ilcrig.errors.DataFileError` whose one-line
message names the file and the problem.

A channel is chosen with ``signal``: ``None`` (the only channel), a name (the
RPC ``DESC.CHAN_n``, the CSV/npz column ``<name>_<unit>`` or just ``<name>``),
or a 1-based channel number (int or a string of digits) as in ``CHAN_n``.
"""

from __future__ import annotations

import csv
import datetime as _dt
import json
import lzma
import math
import os
import re
import struct
import zipfile
import zlib
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ilcrig import _checks
from ilcrig._files import atomic_output
from ilcrig.errors import DataFileError, InputError, InputTypeError

__all__ = [
    "LENGTH_UNITS",
    "MODEL_KEYS",
    "RPC_EXTENSIONS",
    "SIGNAL_EXTENSIONS",
    "Channel",
    "check_model_rate",
    "check_rate",
    "read_channels",
    "read_json",
    "read_model",
    "read_rpc_header",
    "read_signal",
    "read_signals",
    "write_channels",
    "write_json",
    "write_signal",
]

RPC_EXTENSIONS = (".rsp", ".drv", ".tim")
SIGNAL_EXTENSIONS = (".csv", ".npz", *RPC_EXTENSIONS)
#: Length units read_signal(unit="mm") converts, with their size in mm
#: (matched without regard to case).
LENGTH_UNITS = {"mm": 1.0, "m": 1000.0, "cm": 10.0, "um": 1e-3, "µm": 1e-3, "in": 25.4}

_RECORD = 128
_KEY = 32
_BLOCK = 512
_INT16_MAX = 32767
#: A plain decimal number (what CSV cells and RPC values may hold).
_DECIMAL = re.compile(r"[+-]?(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?")
_INTEGER = re.compile(r"[+-]?\d+")
#: Characters a written channel name or unit may not hold (CSV, npz keys).
_BAD_NAME = re.compile(r"[,\"\r\n\0]")


@dataclass(frozen=True)
class Channel:
    """One sampled channel of a data file.

    Parameters
    ----------
    samples : ndarray, shape (n,)
        Samples in `unit`.
    rate_hz : float
        Sample rate, Hz.
    name : str
        Channel name without unit, e.g. ``"displacement"``.
    unit : str
        Unit, e.g. ``"mm"``.
    scale : float or None
        RPC III ``SHORT_INTEGER`` scale (unit per count) the samples came
        with, or None. Writing the channel back as RPC III reuses it, so
        write-back gives the same samples.
    from_unit : str or None
        The unit in the file when :func:`read_signal` converted the channel
        to `unit`; None when it was not converted.
    """

    samples: NDArray[np.float64]
    rate_hz: float
    name: str = "displacement"
    unit: str = "mm"
    scale: float | None = None
    from_unit: str | None = None

    def __post_init__(self) -> None:
        raw = np.asarray(self.samples)
        if raw.dtype.kind == "c":
            raise InputError(f"channel {self.name!r}: samples must be real, got complex values")
        if raw.dtype.kind not in "iuf":
            raise InputTypeError(f"channel {self.name!r}: samples must be numbers, got {raw.dtype}")
        if raw.ndim != 1:
            raise InputError(f"channel {self.name!r}: samples must be 1-D, got shape {raw.shape}")
        object.__setattr__(self, "samples", np.asarray(raw, dtype=np.float64))
        object.__setattr__(self, "rate_hz", _checks.positive(self.rate_hz, "rate_hz"))
        for key in ("name", "unit"):
            if not isinstance(getattr(self, key), str):
                raise InputTypeError(f"channel {key} must be a string")
        if self.scale is not None:
            object.__setattr__(self, "scale", _checks.real(self.scale, "scale"))

    @property
    def column(self) -> str:
        """The CSV / npz column name ``<name>_<unit>``."""
        return f"{self.name}_{self.unit}" if self.unit else self.name

    @property
    def conversion(self) -> str | None:
        """``"converted <name>_<from> to <unit> (× f)"`` or None (not converted)."""
        if self.from_unit is None:
            return None
        factor = LENGTH_UNITS.get(self.from_unit.lower())
        size = "" if factor is None else f" (× {factor:g})"
        return f"converted {self.name}_{self.from_unit} to {self.unit}{size}"


# --------------------------------------------------------------------------
# helpers
# --------------------------------------------------------------------------


def _path(path: object, name: str = "path") -> Path:
    if not isinstance(path, str | os.PathLike):
        raise InputTypeError(f"{name} must be a str or os.PathLike, got {type(path).__name__}")
    return Path(path)


def _ext(path: Path) -> str:
    ext = path.suffix.lower()
    if ext not in SIGNAL_EXTENSIONS:
        raise DataFileError(
            path,
            f"unknown file type {ext or '(none)'!r}; use one of " + ", ".join(SIGNAL_EXTENSIONS),
        )
    return ext


def _split_column(column: str) -> tuple[str, str]:
    name, sep, unit = column.rpartition("_")
    if not sep or not name:
        return column, ""
    return name, unit


def _check_finite(path: Path, ch: Channel) -> None:
    bad = np.flatnonzero(~np.isfinite(ch.samples))
    if bad.size:
        raise DataFileError(path, f"channel {ch.name!r} is not finite at sample {int(bad[0])}")


def _rate_from_dt(dt: float) -> float:
    rate = 1.0 / dt if dt > 0 else math.inf
    if not math.isfinite(rate):
        return rate
    if abs(rate - round(rate)) <= 1e-6 * rate:
        rate = float(round(rate))
    return rate


def _unique_names(p: Path, chans: list[Channel], where: str = "") -> None:
    seen: dict[str, int] = {}
    for i, c in enumerate(chans, start=1):
        for key in {c.name, c.column}:
            if key in seen and seen[key] != i:
                raise DataFileError(
                    p, f"{where}channels {seen[key]} and {i} are both named {key!r}"
                )
            seen[key] = i


# --------------------------------------------------------------------------
# public API
# --------------------------------------------------------------------------


def read_channels(path: str | os.PathLike[str]) -> list[Channel]:
    """Read every channel of a data file, format by extension.

    Parameters
    ----------
    path : str or os.PathLike
        A ``.csv``, ``.npz``, ``.rsp``, ``.drv`` or ``.tim`` file.

    Returns
    -------
    list of Channel
        At least one, all of the same length and rate, all finite, with
        unique names.

    Raises
    ------
    DataFileError
        Missing, empty, malformed or non-finite file (one-line message naming
        the file and the problem).
    """
    p = _path(path)
    ext = _ext(p)
    if not p.is_file():
        raise DataFileError(p, "no such file" if not p.exists() else "is not a regular file")
    try:
        if ext == ".csv":
            chans = _read_csv(p)
        elif ext == ".npz":
            chans = _read_npz(p)
        else:
            chans = _read_rpc(p)
    except DataFileError:
        raise
    except InputError as exc:
        raise DataFileError(p, str(exc)) from None
    except (OSError, ValueError, KeyError, EOFError, csv.Error) as exc:
        raise DataFileError(p, f"cannot read: {exc}") from exc
    if not chans:
        raise DataFileError(p, "holds no channel")
    for ch in chans:
        if ch.samples.size == 0:
            raise DataFileError(p, f"channel {ch.name!r} is empty")
        if ch.samples.size > _checks.MAX_SAMPLES:
            raise DataFileError(
                p, f"has {ch.samples.size} samples; at most {_checks.MAX_SAMPLES} are supported"
            )
        _check_finite(p, ch)
    _unique_names(p, chans)
    return chans


def read_signal(
    path: str | os.PathLike[str],
    signal: str | int | None = None,
    *,
    rate_hz: float | None = None,
    unit: str | None = None,
) -> Channel:
    """Read one channel of a data file.

    Parameters
    ----------
    path : str or os.PathLike
        Data file (see :func:`read_channels`).
    signal : str or int or None, optional
        Channel name or 1-based number; None takes the only channel and is an
        error for a multi-channel file.
    rate_hz : float, optional
        Expected sample rate, Hz (e.g. the model's); a different rate is an
        error.
    unit : {None, "mm"}, optional
        ``"mm"``: the channel must be a length; mm is taken as it is, the
        units of :data:`LENGTH_UNITS` are converted to mm (the returned
        channel's `from_unit` and `conversion` say so), any other unit or
        none is an error. None: any unit, as in the file.

    Returns
    -------
    Channel

    Raises
    ------
    DataFileError
        As :func:`read_channels`, or an unknown channel, a rate mismatch, or
        a unit that is not a length.
    """
    p = _path(path)
    if unit is not None and unit != "mm":
        raise InputError(f"unit must be None or 'mm', got {unit!r}")
    if rate_hz is not None:
        rate_hz = _checks.positive(rate_hz, "rate_hz")
    if signal is not None and (isinstance(signal, bool) or not isinstance(signal, str | int)):
        raise InputTypeError(f"signal must be a channel name or number, got {signal!r}")
    chans = read_channels(p)
    ch = _select(p, chans, signal)
    if rate_hz is not None:
        check_rate(p, ch, rate_hz)
    if unit == "mm":
        ch = _as_mm(p, ch)
    return ch


def read_signals(
    path: str | os.PathLike[str],
    signals: Sequence[str | int] | None = None,
    *,
    rate_hz: float | None = None,
    unit: str | None = None,
) -> list[Channel]:
    """Read several channels of a data file, in the order asked for.

    Parameters
    ----------
    path : str or os.PathLike
        Data file (see :func:`read_channels`).
    signals : sequence of (str or int), optional
        Channel names or 1-based numbers, each once; None: every channel, in
        the file's order.
    rate_hz : float, optional
        Expected sample rate, Hz.
    unit : {None, "mm"}, optional
        ``"mm"``: every channel must be a length, converted to mm as
        :func:`read_signal` does; None: any unit, as in the file.

    Returns
    -------
    list of Channel

    Raises
    ------
    DataFileError
        As :func:`read_signal`, or a channel asked for twice.
    """
    p = _path(path)
    if unit is not None and unit != "mm":
        raise InputError(f"unit must be None or 'mm', got {unit!r}")
    if rate_hz is not None:
        rate_hz = _checks.positive(rate_hz, "rate_hz")
    if signals is not None and (
        isinstance(signals, str | bytes)
        or not isinstance(signals, Sequence)
        or not all(isinstance(s, str | int) and not isinstance(s, bool) for s in signals)
    ):
        raise InputTypeError("signals must be a sequence of channel names or numbers")
    chans = read_channels(p)
    picked = chans if signals is None else [_select(p, chans, s) for s in signals]
    seen = [id(c) for c in picked]
    if len(set(seen)) != len(seen):
        dup = next(c for i, c in enumerate(picked) if seen.index(id(c)) != i)
        raise DataFileError(p, f"channel {dup.name!r} is asked for twice")
    if rate_hz is not None:
        check_rate(p, picked[0], rate_hz)
    return [_as_mm(p, c) for c in picked] if unit == "mm" else picked


def _as_mm(p: Path, ch: Channel) -> Channel:
    u = ch.unit.lower()
    if u == "mm":
        return ch if ch.unit == "mm" else Channel(ch.samples, ch.rate_hz, ch.name, "mm", ch.scale)
    if u in LENGTH_UNITS:
        f = LENGTH_UNITS[u]
        with np.errstate(over="ignore"):
            x = ch.samples * f
        out = Channel(
            x, ch.rate_hz, ch.name, "mm", None if ch.scale is None else ch.scale * f, ch.unit
        )
        bad = np.flatnonzero(~np.isfinite(x))
        if bad.size:
            raise DataFileError(
                p, f"channel {ch.column!r} is not finite in mm at sample {int(bad[0])}"
            )
        return out
    hint = "UNITS.CHAN_n" if p.suffix.lower() in RPC_EXTENSIONS else "<name>_<unit>"
    what = f"has unit {ch.unit!r}, which is not a length" if ch.unit else f"has no unit ({hint})"
    raise DataFileError(
        p,
        f"channel {ch.column!r} {what}; ilcrig needs displacement in mm "
        "(m, cm, um and in are converted)",
    )


def _select(p: Path, chans: list[Channel], signal: str | int | None) -> Channel:
    names = ", ".join(f"{i + 1}:{c.name}" for i, c in enumerate(chans))
    if signal is None:
        if len(chans) == 1:
            return chans[0]
        raise DataFileError(
            p, f"has {len(chans)} channels ({names}); choose one with --signal NAME|INDEX"
        )
    if isinstance(signal, int) or (isinstance(signal, str) and signal.isdigit()):
        i = int(signal)
        if not 1 <= i <= len(chans):
            raise DataFileError(p, f"no channel {i} (channels {names})")
        return chans[i - 1]
    for c in chans:
        if signal in (c.name, c.column):
            return c
    raise DataFileError(p, f"no channel named {signal!r} (channels {names})")


def check_rate(path: str | os.PathLike[str], channel: Channel, rate_hz: float) -> None:
    """Raise DataFileError unless `channel` is sampled at `rate_hz`.

    Parameters
    ----------
    path : str or os.PathLike
        The file the channel came from (for the message).
    channel : Channel
    rate_hz : float
        Expected rate, Hz; a relative difference above 1e-6 is an error.
    """
    rate = _checks.positive(rate_hz, "rate_hz")
    if not isinstance(channel, Channel):
        raise InputTypeError(f"channel must be a Channel, got {type(channel).__name__}")
    if abs(channel.rate_hz - rate) > 1e-6 * rate:
        raise DataFileError(
            path, f"sample rate {channel.rate_hz:g} Hz differs from the expected {rate:g} Hz"
        )


def check_model_rate(
    path: str | os.PathLike[str], model_rate_hz: float, rig_rate_hz: float
) -> None:
    """Raise DataFileError unless the model of `path` is at the rig's rate.

    Parameters
    ----------
    path : str or os.PathLike
        The model file (for the message).
    model_rate_hz, rig_rate_hz : float
        Hz; a relative difference above 1e-6 is an error.
    """
    if abs(rig_rate_hz - model_rate_hz) > 1e-6 * model_rate_hz:
        raise DataFileError(
            path, f"model rate {model_rate_hz:g} Hz differs from the rig's {rig_rate_hz:g} Hz"
        )


def write_channels(
    path: str | os.PathLike[str], channels: Sequence[Channel], *, data_type: str = "SHORT_INTEGER"
) -> None:
    """Write channels to a data file atomically, format by extension.

    Parameters
    ----------
    path : str or os.PathLike
        ``.csv``, ``.npz``, ``.rsp``, ``.drv`` or ``.tim``.
    channels : sequence of Channel
        One or more, of equal length and rate, finite, with unique names that
        hold no ``,``, quote or line break (and a unit without ``_``).
    data_type : {"SHORT_INTEGER", "FLOATING_POINT"}, optional
        RPC III data type (ignored for other formats). ``SHORT_INTEGER`` uses
        each channel's `scale` if set, otherwise ``max|x| / 32767``.

    Raises
    ------
    DataFileError
        Unknown extension, unequal channels, non-finite samples, a sample
        that does not fit the given SHORT_INTEGER scale, a bad channel name.
    """
    p = _path(path)
    ext = _ext(p)
    data_type = _checks.one_of(
        data_type.upper() if isinstance(data_type, str) else data_type,
        "data_type",
        ("SHORT_INTEGER", "FLOATING_POINT"),
    )
    if isinstance(channels, Channel) or not isinstance(channels, Sequence):
        raise InputTypeError("channels must be a sequence of Channel")
    chans = list(channels)
    if not chans:
        raise DataFileError(p, "nothing to write")
    if not all(isinstance(c, Channel) for c in chans):
        raise InputTypeError("channels must be a sequence of Channel")
    n, rate = chans[0].samples.size, chans[0].rate_hz
    for c in chans:
        if c.samples.ndim != 1 or c.samples.size != n or c.rate_hz != rate:
            raise DataFileError(p, "channels differ in shape or rate")
        if n == 0:
            raise DataFileError(p, f"channel {c.name!r} is empty")
        if not c.name or _BAD_NAME.search(c.name) or _BAD_NAME.search(c.unit) or "_" in c.unit:
            raise DataFileError(
                p,
                f"channel name {c.name!r} / unit {c.unit!r} cannot be written (empty, or "
                "holds a comma, quote, line break, or an underscore in the unit)",
            )
        if c.column in ("time_s", "rate_hz"):
            raise DataFileError(p, f"channel name {c.column!r} is reserved")
        _check_finite(p, c)
    _unique_names(p, chans, "cannot write: ")
    if ext == ".csv":
        _write_csv(p, chans)
    elif ext == ".npz":
        _write_npz(p, chans)
    else:
        _write_rpc(p, chans, data_type=data_type)


def write_signal(
    path: str | os.PathLike[str],
    samples: ArrayLike,
    rate_hz: float,
    *,
    name: str = "displacement",
    unit: str = "mm",
    data_type: str = "SHORT_INTEGER",
) -> None:
    """Write one channel (see :func:`write_channels`).

    Parameters
    ----------
    path : str or os.PathLike
    samples : array_like, shape (n,)
        Samples in `unit`; real and finite.
    rate_hz : float
        Sample rate, Hz.
    name, unit : str, optional
        Channel name and unit; default ``displacement``, ``mm``.
    data_type : str, optional
        RPC III data type.
    """
    p = _path(path)
    try:
        ch = Channel(_checks.signal(samples, "samples"), rate_hz, name, unit)
    except InputTypeError:
        raise
    except InputError as exc:
        raise DataFileError(p, str(exc)) from None
    write_channels(p, [ch], data_type=data_type)


# --------------------------------------------------------------------------
# CSV
# --------------------------------------------------------------------------


def _cell(p: Path, line: int, column: str, cell: str) -> float:
    text = cell.strip(" \t")
    try:
        v = float(text)
    except ValueError:
        v = None
    if v is not None and not math.isfinite(v):
        raise DataFileError(p, f"line {line}: {column} is not finite ({text})")
    if v is None or not _DECIMAL.fullmatch(text):
        raise DataFileError(p, f"line {line}: {column} is not a number: {text[:40]!r}")
    return v


def _read_csv(p: Path) -> list[Channel]:
    with open(p, newline="", encoding="utf-8-sig") as f:
        rows = csv.reader(f)
        header = next(rows, None)
        if header is None:
            raise DataFileError(p, "is empty")
        header = [h.strip(" \t") for h in header]
        if len(header) < 2 or header[0] != "time_s" or not all(header[1:]):
            raise DataFileError(
                p,
                "line 1: header must be time_s,<name>_<unit>[,...], got " + ",".join(header)[:80],
            )
        cols: list[list[float]] = [[] for _ in header]
        blank = 0  # line number of a blank line after the header, 0: none yet
        for row in rows:
            line = rows.line_num
            if not row or all(not c.strip(" \t") for c in row):
                blank = blank or line
                continue
            if blank:
                raise DataFileError(p, f"line {blank}: empty line between samples")
            if len(row) != len(header):
                raise DataFileError(p, f"line {line}: {len(row)} fields, header has {len(header)}")
            if len(cols[0]) >= _checks.MAX_SAMPLES:
                raise DataFileError(
                    p, f"has more than {_checks.MAX_SAMPLES} samples; that many are not supported"
                )
            for j, cell in enumerate(row):
                cols[j].append(_cell(p, line, header[j], cell))
    if not cols[0]:
        raise DataFileError(p, "has a header but no samples")
    t = np.asarray(cols[0])
    rate = _csv_rate(p, t)
    out = []
    for j in range(1, len(header)):
        name, unit = _split_column(header[j])
        out.append(Channel(np.asarray(cols[j]), rate, name, unit))
    return out


def _csv_rate(p: Path, t: NDArray[np.float64]) -> float:
    """The sample rate of uniform times `t`, or DataFileError naming the line."""
    n = t.size
    if n < 2:
        raise DataFileError(p, "needs at least two samples to know the rate")
    dt = np.diff(t)
    first = float(dt[0])
    if first <= 0:
        raise DataFileError(p, "line 3: time_s does not increase")
    bad = np.flatnonzero(np.abs(dt - first) > 0.5 * first)  # a gross step, for the message
    if bad.size:
        raise DataFileError(
            p,
            f"line {int(bad[0]) + 3}: time_s is not uniformly spaced "
            f"(step {dt[bad[0]]:g} s, expected {first:g} s)",
        )
    i = np.arange(n, dtype=np.float64)
    di = i - i.mean()
    slope = float(di @ (t - t.mean()) / (di @ di))  # least squares: robust to jittered ends
    estimate = _rate_from_dt(slope)
    if not (math.isfinite(estimate) and estimate > 0):
        raise DataFileError(p, f"time_s gives no usable rate (step {slope:g} s)")
    # a whole number of Hz when every time is on its grid (jitter biases the estimate)
    for rate in dict.fromkeys((float(round(estimate)) or estimate, estimate)):
        off = np.abs(t - t[0] - i / rate) * rate
        late = np.flatnonzero(off > 0.25)
        if not late.size:
            return rate
    k = int(late[0])
    raise DataFileError(
        p,
        f"line {k + 2}: time_s is not uniformly spaced ({t[k]:.9g} s is "
        f"{off[k]:.2f} samples off the {rate:g} Hz grid)",
    )


def _write_csv(p: Path, chans: list[Channel]) -> None:
    n, rate = chans[0].samples.size, chans[0].rate_hz
    t = np.arange(n) / rate
    data = np.column_stack([t] + [c.samples for c in chans])
    with atomic_output(p, "w") as f:
        f.write(",".join(["time_s"] + [c.column for c in chans]) + "\n")
        np.savetxt(f, data, delimiter=",", fmt="%.10g")


# --------------------------------------------------------------------------
# npz
# --------------------------------------------------------------------------

#: What zipfile, zlib, lzma and numpy's header parser raise on a corrupt archive.
_ZIP_ERRORS = (
    zipfile.BadZipFile,
    zlib.error,
    lzma.LZMAError,
    struct.error,
    NotImplementedError,  # an unsupported compression method
    RuntimeError,  # an encrypted member
    EOFError,
    OSError,
    ValueError,
    KeyError,
    IndexError,
    OverflowError,
    SyntaxError,  # numpy's header parser on a malformed dict literal
    TypeError,
    MemoryError,
)


def _npy_member(p: Path, zf: zipfile.ZipFile, info: zipfile.ZipInfo) -> NDArray[np.float64]:
    key = info.filename.removesuffix(".npy")
    with zf.open(info) as f:
        version = np.lib.format.read_magic(f)
        if version == (1, 0):
            shape, fortran, dtype = np.lib.format.read_array_header_1_0(f)
        elif version == (2, 0):
            shape, fortran, dtype = np.lib.format.read_array_header_2_0(f)
        else:
            raise DataFileError(p, f"entry {key!r}: .npy format {version} is not supported")
        if dtype.kind == "c":
            raise DataFileError(p, f"entry {key!r} holds complex numbers; a channel is real")
        if dtype.kind not in "iuf" or dtype.hasobject:
            raise DataFileError(p, f"entry {key!r} holds {dtype}, not real numbers")
        count = math.prod(shape)
        if count > _checks.MAX_SAMPLES:
            raise DataFileError(
                p, f"entry {key!r} has {count} values; at most {_checks.MAX_SAMPLES} are supported"
            )
        nbytes = count * dtype.itemsize
        if info.file_size != f.tell() + nbytes:
            raise DataFileError(
                p,
                f"entry {key!r} has {info.file_size - f.tell()} data bytes, "
                f"its header says {nbytes}",
            )
        data = f.read(nbytes + 1)  # to the end: zipfile checks the CRC there
    if len(data) != nbytes:
        raise DataFileError(p, f"entry {key!r} is truncated")
    arr = np.frombuffer(data, dtype=dtype).reshape(shape, order="F" if fortran else "C")
    return np.asarray(arr, dtype=np.float64)


def _read_npz(p: Path) -> list[Channel]:
    with open(p, "rb") as fh:
        magic = fh.read(4)
    if magic != b"PK\x03\x04":
        if magic.startswith(b"\x93NUM"):
            raise DataFileError(p, "is a single .npy array, not an .npz archive")
        raise DataFileError(p, "is not an .npz archive (a zip of .npy arrays)")
    arrays: dict[str, NDArray[np.float64]] = {}
    try:
        with zipfile.ZipFile(p) as zf:
            for info in zf.infolist():
                name = info.filename
                if not name.endswith(".npy") or info.is_dir():
                    raise DataFileError(p, f"entry {name[:40]!r} is not a .npy array")
                key = name[: -len(".npy")]
                if key in arrays:
                    raise DataFileError(p, f"entry {key!r} appears twice")
                arrays[key] = _npy_member(p, zf, info)
    except DataFileError:
        raise
    except _ZIP_ERRORS as exc:
        raise DataFileError(p, f"is not a valid .npz archive: {exc}") from None
    if "rate_hz" not in arrays:
        raise DataFileError(p, "has no rate_hz entry")
    r = arrays.pop("rate_hz")
    if r.size != 1:
        raise DataFileError(p, f"rate_hz must be one number, got shape {r.shape}")
    rate = float(r.reshape(()))
    if not (math.isfinite(rate) and rate > 0):
        raise DataFileError(p, f"rate_hz is not a positive number: {rate}")
    out = []
    for key, a in arrays.items():
        if a.ndim != 1:
            raise DataFileError(p, f"entry {key!r} is not 1-D (shape {a.shape})")
        name, unit = _split_column(key)
        out.append(Channel(a, rate, name, unit))
    if out and len({c.samples.size for c in out}) > 1:
        raise DataFileError(p, "channels differ in length")
    return out


def _write_npz(p: Path, chans: list[Channel]) -> None:
    arrays = {c.column: c.samples for c in chans}
    if len(arrays) != len(chans) or "rate_hz" in arrays:
        raise DataFileError(p, "channel names must be unique and not 'rate_hz'")
    with atomic_output(p, "wb") as f:
        np.savez(f, rate_hz=np.float64(chans[0].rate_hz), **arrays)  # type: ignore[arg-type]


# --------------------------------------------------------------------------
# RPC III
# --------------------------------------------------------------------------


def read_rpc_header(path: str | os.PathLike[str]) -> dict[str, str]:
    """Read the header of an RPC III file as an ordered keyword -> value dict.

    Parameters
    ----------
    path : str or os.PathLike

    Returns
    -------
    dict of str to str
        Keywords in file order; values stripped of padding.

    Raises
    ------
    DataFileError
        Not an RPC III header, or a malformed one (a repeated or empty
        keyword, a keyword that is not printable ASCII, a truncated header).
    """
    p = _path(path)
    try:
        with open(p, "rb") as f:
            head = f.read(3 * _RECORD)
            if len(head) < 3 * _RECORD:
                raise DataFileError(p, "is too short for an RPC III header")
            try:
                first = _parse_records(p, head, 3)
            except DataFileError:
                first = {}
            keys = list(first)
            if keys != ["FORMAT", "NUM_HEADER_BLOCKS", "NUM_PARAMS"]:
                raise DataFileError(
                    p,
                    "is not RPC III: the first keywords must be FORMAT, "
                    f"NUM_HEADER_BLOCKS, NUM_PARAMS (got {', '.join(keys)[:80] or 'others'})",
                )
            nblocks = _int(p, first, "NUM_HEADER_BLOCKS")
            nparams = _int(p, first, "NUM_PARAMS")
            if nparams < 3 or nparams > 4 * nblocks:
                raise DataFileError(
                    p, f"NUM_PARAMS {nparams} does not fit NUM_HEADER_BLOCKS {nblocks}"
                )
            size = os.fstat(f.fileno()).st_size
            if nblocks * _BLOCK > size:
                raise DataFileError(p, f"header is truncated ({size} of {nblocks * _BLOCK} bytes)")
            f.seek(0)
            raw = f.read(nblocks * _BLOCK)
            if len(raw) < nblocks * _BLOCK:
                raise DataFileError(
                    p, f"header is truncated ({len(raw)} of {nblocks * _BLOCK} bytes)"
                )
    except OSError as exc:
        raise DataFileError(p, f"cannot read: {exc.strerror or exc}") from exc
    return _parse_records(p, raw, nparams)


def _parse_records(p: Path, raw: bytes, n: int) -> dict[str, str]:
    out: dict[str, str] = {}
    for i in range(n):
        rec = raw[i * _RECORD : (i + 1) * _RECORD]
        kb = rec[:_KEY].split(b"\0", 1)[0].strip(b" ")
        if not kb:
            raise DataFileError(p, f"header record {i + 1} has an empty keyword")
        if not (kb.isascii() and kb.decode("ascii").isprintable() and b" " not in kb):
            raise DataFileError(
                p, f"header record {i + 1} has a keyword that is not printable ASCII"
            )
        key = kb.decode("ascii")
        if key in out:
            raise DataFileError(
                p,
                f"header keyword {key} appears twice "
                f"(records {list(out).index(key) + 1} and {i + 1})",
            )
        out[key] = rec[_KEY:].split(b"\0", 1)[0].decode("latin-1").strip()
    return out


def _int(p: Path, h: dict[str, str], key: str, default: int | None = None) -> int:
    if key not in h:
        if default is None:
            raise DataFileError(p, f"header keyword {key} is missing")
        return default
    if not _INTEGER.fullmatch(h[key]):
        raise DataFileError(p, f"header keyword {key} is not an integer: {h[key][:40]!r}")
    v = int(h[key])
    if v < 0:
        raise DataFileError(p, f"header keyword {key} is negative: {v}")
    return v


def _float(p: Path, h: dict[str, str], key: str, default: float | None = None) -> float:
    if key not in h:
        if default is None:
            raise DataFileError(p, f"header keyword {key} is missing")
        return default
    if not _DECIMAL.fullmatch(h[key]):
        raise DataFileError(p, f"header keyword {key} is not a number: {h[key][:40]!r}")
    v = float(h[key])
    if not math.isfinite(v):
        raise DataFileError(p, f"header keyword {key} is not finite: {h[key][:40]!r}")
    return v


_BYTE_ORDER = {"BINARY": "<", "BINARY_IEEE_LITTLE_END": "<", "BINARY_IEEE_BIG_END": ">"}
_CHAN_KEY = re.compile(r"(.+)\.CHAN_(\d+)")


def _read_rpc(p: Path) -> list[Channel]:
    h = read_rpc_header(p)
    fmt = h["FORMAT"].upper()
    if fmt not in _BYTE_ORDER:
        raise DataFileError(
            p,
            f"FORMAT {h['FORMAT'][:40]!r} is not supported (BINARY, "
            "BINARY_IEEE_LITTLE_END, BINARY_IEEE_BIG_END)",
        )
    if h.get("FILE_TYPE", "TIME_HISTORY").upper() != "TIME_HISTORY":
        raise DataFileError(p, f"FILE_TYPE {h['FILE_TYPE'][:40]!r} is not TIME_HISTORY")
    dtype_name = h.get("DATA_TYPE", "SHORT_INTEGER").upper()
    if dtype_name == "SHORT_INTEGER":
        dtype = np.dtype(_BYTE_ORDER[fmt] + "i2")
    elif dtype_name == "FLOATING_POINT":
        dtype = np.dtype(_BYTE_ORDER[fmt] + "f4")
    else:
        raise DataFileError(
            p,
            f"DATA_TYPE {h['DATA_TYPE'][:40]!r} is not supported (SHORT_INTEGER, FLOATING_POINT)",
        )
    nchan = _int(p, h, "CHANNELS")
    ppf = _int(p, h, "PTS_PER_FRAME")
    ppg = _int(p, h, "PTS_PER_GROUP")
    frames = _int(p, h, "FRAMES")
    half = _int(p, h, "HALF_FRAMES", 0)
    dt = _float(p, h, "DELTA_T")
    if nchan < 1 or ppf < 1 or ppg < 1 or dt <= 0:
        raise DataFileError(
            p, "CHANNELS, PTS_PER_FRAME, PTS_PER_GROUP and DELTA_T must be positive"
        )
    if ppg % ppf:
        raise DataFileError(p, f"PTS_PER_GROUP {ppg} is not a multiple of PTS_PER_FRAME {ppf}")
    if half > 1:
        raise DataFileError(p, f"HALF_FRAMES is {half}; it is 0 or 1")
    for key in h:
        m = _CHAN_KEY.fullmatch(key)
        if m and not m.group(1).startswith("PART.") and not 1 <= int(m.group(2)) <= nchan:
            raise DataFileError(p, f"header keyword {key} names a channel beyond CHANNELS {nchan}")
    npts = frames * ppf + half * (ppf // 2)
    if npts == 0:
        raise DataFileError(p, "holds no samples (FRAMES 0)")
    if npts > _checks.MAX_SAMPLES:
        raise DataFileError(
            p, f"header says {npts} points; at most {_checks.MAX_SAMPLES} are supported"
        )
    rate = _rate_from_dt(dt)
    if not math.isfinite(rate):
        raise DataFileError(p, f"DELTA_T {h['DELTA_T']} gives no usable rate")
    ngroups = -(-npts // ppg)
    offset = _int(p, h, "NUM_HEADER_BLOCKS") * _BLOCK
    need = ngroups * nchan * ppg
    size = p.stat().st_size - offset
    if size < need * dtype.itemsize:
        raise DataFileError(
            p, f"data section is truncated: {size} bytes, the header needs {need * dtype.itemsize}"
        )
    if size - need * dtype.itemsize >= _BLOCK:
        raise DataFileError(
            p,
            f"data section has {size} bytes, the header describes {need * dtype.itemsize} "
            "(CHANNELS, FRAMES, PTS_PER_FRAME or PTS_PER_GROUP is wrong)",
        )
    raw = np.fromfile(p, dtype=dtype, count=need, offset=offset)
    data = raw.reshape(ngroups, nchan, ppg).transpose(1, 0, 2).reshape(nchan, -1)[:, :npts]
    if "ILCRIG_NUM_POINTS" in h:
        n_true = _int(p, h, "ILCRIG_NUM_POINTS")
        if not max(0, npts - ppf) < n_true <= npts:
            raise DataFileError(
                p, f"ILCRIG_NUM_POINTS {n_true} is outside {max(1, npts - ppf + 1)}..{npts}"
            )
        data = data[:, :n_true]
    out = []
    for c in range(1, nchan + 1):
        counts = data[c - 1].astype(np.float64)
        name = h.get(f"DESC.CHAN_{c}", f"channel{c}") or f"channel{c}"
        unit = h.get(f"UNITS.CHAN_{c}", "")
        if dtype_name == "SHORT_INTEGER":
            scale = _float(p, h, f"SCALE.CHAN_{c}", 1.0)
            if scale == 0.0:
                raise DataFileError(p, f"SCALE.CHAN_{c} is 0")
            with np.errstate(over="ignore"):
                x = counts * scale
            if not np.all(np.isfinite(x)):
                raise DataFileError(p, f"SCALE.CHAN_{c} {scale:g} makes the samples overflow")
            out.append(Channel(x, rate, name, unit, scale))
        else:
            out.append(Channel(counts, rate, name, unit))
    return out


def _frame_size(n: int) -> tuple[int, int]:
    """Frame size and the padded length for `n` points."""
    for ppf in (1024, 1000, 512, 500, 256, 250, 200, 128, 100):
        if n % ppf == 0:
            return ppf, n
    if n < 1024:
        return n, n
    return 1024, -(-n // 1024) * 1024


def _write_rpc(p: Path, chans: list[Channel], *, data_type: str) -> None:
    n, rate = chans[0].samples.size, chans[0].rate_hz
    ppf, npad = _frame_size(n)
    time_type = {".drv": "DRIVE", ".rsp": "RESPONSE", ".tim": "RESPONSE"}[p.suffix.lower()]
    records: list[tuple[str, str]] = [
        ("FILE_TYPE", "TIME_HISTORY"),
        ("TIME_TYPE", time_type),
        ("DATA_TYPE", data_type),
        ("DELTA_T", repr(1.0 / rate)),
        ("CHANNELS", str(len(chans))),
        ("PTS_PER_FRAME", str(ppf)),
        ("PTS_PER_GROUP", str(npad)),
        ("FRAMES", str(npad // ppf)),
        ("HALF_FRAMES", "0"),
        ("REPEATS", "1"),
        ("BYPASS_FILTER", "0"),
        ("PARTITIONS", "1"),
        ("PART.CHAN_1", "1"),
        ("PART.NCHAN_1", str(len(chans))),
        ("DATE", _dt.datetime.now().strftime("%H:%M:%S %d-%b-%y").upper()),
        ("OPERATION", "ilcrig"),
    ]
    if npad != n:
        records.append(("ILCRIG_NUM_POINTS", str(n)))
    blocks = []
    for c, ch in enumerate(chans, start=1):
        x = ch.samples
        if npad != n:
            x = np.concatenate([x, np.full(npad - n, x[-1])])
        if data_type == "SHORT_INTEGER":
            scale = ch.scale
            peak = float(np.max(np.abs(x)))
            if scale is None or not scale > 0:
                scale = peak / _INT16_MAX if peak > 0 else 1.0
                if scale == 0.0:  # a subnormal peak: one count is the peak
                    scale = peak
            counts = np.round(x / scale)
            over = np.flatnonzero(np.abs(counts) > _INT16_MAX)
            if over.size:
                i = int(over[0])
                raise DataFileError(
                    p,
                    f"channel {ch.name!r} sample {i} ({x[i]:g}) does "
                    f"not fit 16 bits at scale {scale:g}",
                )
            blocks.append(counts.astype("<i2"))
        else:
            scale = 1.0
            with np.errstate(over="ignore"):
                f32 = x.astype("<f4")
            if not np.all(np.isfinite(f32)):
                raise DataFileError(p, f"channel {ch.name!r} does not fit 32-bit floats")
            blocks.append(f32)
        records += [
            (f"DESC.CHAN_{c}", ch.name),
            (f"UNITS.CHAN_{c}", ch.unit),
            (f"SCALE.CHAN_{c}", repr(float(scale))),
            (f"UPPER_LIMIT.CHAN_{c}", "1.0"),
            (f"LOWER_LIMIT.CHAN_{c}", "-1.0"),
            (f"MAP.CHAN_{c}", str(c)),
        ]
    nparams = len(records) + 3
    nblocks = -(-nparams // 4)
    records = [
        ("FORMAT", "BINARY_IEEE_LITTLE_END"),
        ("NUM_HEADER_BLOCKS", str(nblocks)),
        ("NUM_PARAMS", str(nparams)),
        *records,
    ]
    header = bytearray(nblocks * _BLOCK)
    for i, (k, v) in enumerate(records):
        kb, vb = k.encode("ascii"), v.encode("latin-1", "replace")
        if len(kb) > _KEY or len(vb) > _RECORD - _KEY:
            raise DataFileError(p, f"header keyword {k} or its value is too long")
        header[i * _RECORD : i * _RECORD + len(kb)] = kb
        header[i * _RECORD + _KEY : i * _RECORD + _KEY + len(vb)] = vb
    with atomic_output(p, "wb") as f:
        f.write(bytes(header))
        for b in blocks:  # one group: every channel's points in turn
            f.write(b.tobytes())


# --------------------------------------------------------------------------
# JSON
# --------------------------------------------------------------------------


def _no_duplicates(pairs: list[tuple[str, Any]]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for k, v in pairs:
        if k in out:
            raise ValueError(f"key {k!r} appears twice")
        out[k] = v
    return out


def _no_constant(name: str) -> Any:
    raise ValueError(f"{name} is not a JSON number")


def read_json(path: str | os.PathLike[str], required: Sequence[str] = ()) -> dict[str, Any]:
    """Read a JSON object, checking that it has the `required` keys.

    UTF-8 with or without a byte-order mark. ``NaN`` and ``Infinity`` (not
    JSON) and a key repeated in an object are errors.

    Parameters
    ----------
    path : str or os.PathLike
    required : sequence of str, optional
        Keys that must be present.

    Returns
    -------
    dict

    Raises
    ------
    DataFileError
        Missing file, invalid JSON (with the line), not an object, or a
        missing key.
    """
    p = _path(path)
    try:
        text = p.read_text(encoding="utf-8-sig")
    except FileNotFoundError:
        raise DataFileError(p, "no such file") from None
    except IsADirectoryError:
        raise DataFileError(p, "is a directory") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise DataFileError(p, f"cannot read: {exc}") from None
    if not text.strip():
        raise DataFileError(p, "is empty")
    try:
        obj = json.loads(text, object_pairs_hook=_no_duplicates, parse_constant=_no_constant)
    except json.JSONDecodeError as exc:
        raise DataFileError(p, f"line {exc.lineno}: invalid JSON: {exc.msg}") from None
    except RecursionError:
        raise DataFileError(p, "invalid JSON: nested too deeply") from None
    except ValueError as exc:
        raise DataFileError(p, f"invalid JSON: {exc}") from None
    if not isinstance(obj, dict):
        raise DataFileError(p, "is not a JSON object")
    for key in required:
        if key not in obj:
            raise DataFileError(p, f"key {key!r} is missing")
    return obj


def write_json(path: str | os.PathLike[str], obj: Any) -> None:
    """Write `obj` as indented JSON, atomically.

    Parameters
    ----------
    path : str or os.PathLike
    obj : JSON-serialisable object (numpy scalars and arrays are converted).

    Raises
    ------
    InputError
        `obj` holds NaN, infinity or something JSON cannot hold.
    """
    try:
        text = json.dumps(obj, indent=2, default=_json_default, allow_nan=False) + "\n"
    except (TypeError, ValueError) as exc:
        raise InputError(f"{_path(path)}: cannot write as JSON: {exc}") from None
    with atomic_output(path, "w") as f:
        f.write(text)


def _json_default(o: Any) -> Any:
    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, np.generic):
        return o.item()
    raise TypeError(f"{type(o).__name__} is not JSON serialisable")


#: Keys a model.json must have (see :meth:`ilcrig.arx.ArxModel.to_dict`).
MODEL_KEYS = ("na", "nb", "nk", "a", "b", "rate_hz")


def read_model(path: str | os.PathLike[str]) -> tuple[Any, dict[str, Any]]:
    """Read a model.json written by ``ilcrig identify``.

    Parameters
    ----------
    path : str or os.PathLike
        The model file.

    Returns
    -------
    model : ArxModel
        The model.
    record : dict
        The whole JSON object (the model's keys plus stimulus, creation time).

    Raises
    ------
    DataFileError
        The file is missing, not JSON, lacks a key of :data:`MODEL_KEYS`,
        holds an invalid model (see :meth:`ilcrig.arx.ArxModel.from_dict`) or
        an unstable one; the message names the file.
    """
    from ilcrig.arx import ArxModel

    d = read_json(path, required=MODEL_KEYS)
    try:
        model = ArxModel.from_dict(d)
    except InputError as exc:
        raise DataFileError(path, str(exc)) from None
    try:
        with np.errstate(all="ignore"):
            poles = np.abs(model.poles)
            response = model.frequency_response(np.linspace(0.0, model.rate_hz / 2, 65))
    except np.linalg.LinAlgError:  # roots of an A whose companion matrix does not converge
        raise DataFileError(path, "holds a model whose poles cannot be computed") from None
    if not np.all(np.isfinite(poles)) or np.any(poles >= 1.0):
        worst = float(np.max(poles)) if np.all(np.isfinite(poles)) else math.inf
        raise DataFileError(
            path,
            f"holds an unstable model (a pole at |z| = {worst:.6g} >= 1); it cannot be inverted",
        )
    if not np.all(np.isfinite(response)) or not np.any(response):
        raise DataFileError(path, "holds a model whose frequency response is not finite or zero")
    return model, d
