"""Rig.play_axes: a play of N coupled axes (protocol 3) against the stand-in's N-axis mode.

The stand-in (fake_target.py, ``axes=N``) computes every axis's response (the
same lag on each) and, with STREAM_ACCEL, every corner's remote sensor (a
coupling matrix times the second difference of the positions); the tests
predict both here and compare sample by sample.
"""

from __future__ import annotations

import uuid

import can
import numpy as np
import pytest

from ilcrig import session
from ilcrig.errors import CaptureError, InputError, RigError, TargetFaultError

from fake_target import DEFAULT_PARAMS, accel_coupling, expected_accel


@pytest.fixture
def channel():
    return f"fake-{uuid.uuid4().hex[:8]}"


def _open(channel, **kw):
    bus = can.Bus(interface="virtual", channel=channel)
    return session.Rig(bus, own_bus=True, timeout_s=kw.pop("timeout_s", 1.0), **kw)


def _lag(u, alpha=0.3):
    """The stand-in's unquantised position of one axis, mm, for drive u (mm)."""
    x, up, out = 0.0, 0.0, []
    for c in np.round(np.asarray(u) / 0.01):
        x += alpha * (up - x)
        up = c / 100.0
        out.append(x)
    return np.array(out)


def _drive(n, axes):
    t = np.arange(n) / 1000.0
    return np.column_stack([(1.0 + 0.5 * a) * np.sin(2 * np.pi * (1.5 + a) * t + a)
                            for a in range(axes)])


@pytest.fixture
def target(channel, fake_target):
    """``start(**kw)``: a started FakeTarget on `channel`."""
    return lambda **kw: fake_target(channel, **kw)


@pytest.mark.parametrize("axes, n", [(2, 3000), (4, 2001)])
def test_play_axes_returns_what_the_target_computes(channel, target, axes, n):
    tgt = target(axes=axes)
    u = _drive(n, axes)
    x = np.column_stack([_lag(u[:, a]) for a in range(axes)])
    seen = []
    with _open(channel) as rig:
        assert rig.axes == axes
        got = rig.play_axes(u, accel=True, progress=lambda d, t: seen.append((d, t)))
        assert tgt.params[tgt.param_ids["STREAM_ACCEL"]] == 0  # off again after the play
        plain = rig.play_axes(u)  # a second play from the same state, without the sensors
    assert isinstance(got, session.AxesPlay)
    assert got.positions_mm.shape == (n, axes) and got.accel_m_s2.shape == (n, axes)
    np.testing.assert_allclose(got.positions_mm, np.round(x * 100) / 100, atol=1e-9)
    acc = np.array(expected_accel(x.tolist(), 1000.0, accel_coupling(axes)))
    np.testing.assert_allclose(got.accel_m_s2, acc, atol=1e-9)
    assert np.ptp(got.accel_m_s2[:, -1]) > 0.5  # the sensors carry the motion, not zeros
    np.testing.assert_array_equal(plain.positions_mm, got.positions_mm)
    assert plain.accel_m_s2 is None
    assert seen[-1] == (n, n) and [d for d, _ in seen] == sorted(d for d, _ in seen)
    assert tgt.errors == []  # every axis's drive SEQ and counter as the target checks them


def test_play_axes_on_one_axis_is_play(channel, target):
    target()
    u = _drive(1001, 1)
    with _open(channel) as rig:
        got = rig.play_axes(u)
        np.testing.assert_array_equal(got.positions_mm[:, 0], rig.play(u[:, 0]))
        with pytest.raises(RigError, match=r"has no remote sensors \(STREAM_ACCEL is UNSUPPORTED"):
            rig.play_axes(u, accel=True)


def test_the_wrong_number_of_axes_is_refused(channel, target):
    tgt = target(axes=4)
    with _open(channel) as rig:
        with pytest.raises(InputError, match=r"drive has 3 axes \(columns\); the target on .* "
                                             r"node 1 has 4 \(its AXES\)"):
            rig.play_axes(np.zeros((100, 3)))
        with pytest.raises(InputError, match=r"drive must be \(n, N\)"):
            rig.play_axes(np.zeros(100))
        u = np.zeros((10, 4))
        u[7, 2] = 400.0
        with pytest.raises(InputError, match=r"drive sample 7 of axis 3 \(400 mm\) is outside"):
            rig.play_axes(u)
        with pytest.raises(InputError, match="not finite"):
            rig.play_axes(np.full((10, 4), np.nan))
    assert tgt.errors == [] and tgt.tick == 0  # nothing was played


@pytest.mark.parametrize("inject, accel, match", [
    ({"drop@RIG_RESPONSE_3": 40}, False,
     r"RIG_RESPONSE_3 frame lost: SEQ 40 \(samples 80-81\) never arrived"),
    ({"dup@RIG_RESPONSE_2": 40}, False,
     r"RIG_RESPONSE_2 frame SEQ 40 duplicated: .* \(at samples 82-83\)"),
    ({"swap@RIG_RESPONSE_4": 40}, False,
     r"RIG_RESPONSE_4 frames out of order: SEQ 40 \(samples 80-81\) arrived after SEQ 41"),
    ({"crc@RIG_RESPONSE_3": 40}, False,
     r"RIG_RESPONSE_3 frame with a bad CRC where SEQ 40 \(samples 80-81\) was expected"),
    ({"drop@RIG_ACCEL_2": 40}, True,
     r"RIG_ACCEL_2 frame lost: SEQ 40 \(samples 80-81\) never arrived"),
    ({"crc@RIG_ACCEL_4": 40}, True,
     r"RIG_ACCEL_4 frame with a bad CRC where SEQ 40 \(samples 80-81\)"),
    ({"stall@RIG_ACCEL_3": 40}, True, r"RIG_ACCEL_3 stream stalled at sample 80"),
    ({"stall": 40}, False, r"RIG_RESPONSE stream stalled at sample 80"),
])
def test_a_bad_frame_of_any_stream_is_refused_naming_it(channel, target, inject, accel, match):
    tgt = target(axes=4, inject=inject)
    with _open(channel, timeout_s=0.5) as rig:
        with pytest.raises(CaptureError, match=match):
            rig.play_axes(_drive(3000, 4), accel=accel)
        assert rig.stop_confirmed  # the host sent STOP and the target confirmed it
    assert tgt.state in (0, 3, 4)


def test_a_fault_names_its_axis_and_the_extended_causes(channel, target):
    """STROKE_LIMIT on axis 3 with WARP_LIMIT in FAULTS_EXT (page 5)."""
    tgt = target(axes=4, inject={"fault": 100, "fault_bit": 3, "fault_axis": 3, "faults_ext": 1})
    with _open(channel, timeout_s=0.5) as rig:
        with pytest.raises(TargetFaultError, match=(
                r"went to FAULT \(STROKE_LIMIT; FAULT_AXIS 3; FAULTS_EXT WARP_LIMIT\) at sample "
                r"100 of 3000; capture refused$")):
            rig.play_axes(_drive(3000, 4))
        assert rig.fault_axis == 3
        del tgt.inject["fault"]  # the next play RESETs the target, which clears the causes
        assert rig.play_axes(_drive(200, 4)).positions_mm.shape == (200, 4)
        assert rig.fault_axis == 0 and rig.counters()["FAULTS_EXT"] == 0


def test_a_fault_that_is_no_axis_own_on_two_axes(channel, target):
    target(axes=2, inject={"fault": 100})
    with _open(channel, timeout_s=0.5) as rig:
        with pytest.raises(TargetFaultError,
                           match=r"FAULT \(UNDERRUN; FAULTS_EXT no fault bit\) at sample 100"):
            rig.play_axes(_drive(3000, 2))


def test_per_axis_parameters_and_bad_axis(channel, target):
    tgt = target(axes=4)
    with _open(channel) as rig:
        assert rig.write_param("KP", 0.004, axis=3) == pytest.approx(0.004)
        assert rig.read_param("KP", axis=3) == pytest.approx(0.004)
        assert rig.read_param("KP", axis=1) == pytest.approx(DEFAULT_PARAMS["KP"] * 1e-9)
        assert rig.read_param("LIMIT_STROKE", axis=4) == pytest.approx(250.0)
        with pytest.raises(RigError, match="target refused writing RATE_HZ of axis 2: BAD_AXIS"):
            rig.write_param("RATE_HZ", 500, axis=2)
        assert rig.read_param("RATE_HZ") == 1000.0
        assert rig.write_param("LIMIT_WARP", 5.0) == pytest.approx(5.0)  # several axes take it
        got = rig.counters()
        assert got["FAULTS_EXT"] == 0 and "WORST_LATENESS_US" in got  # page 5 on 4 axes
    assert tgt.axis_params[2][tgt.param_ids["KP"]] == 4_000_000
    assert tgt.errors == []


def test_a_multi_axis_target_without_remote_sensors(channel, target):
    target(axes=2, sensors=False)
    with _open(channel) as rig:
        with pytest.raises(RigError, match=r"node 1 has no remote sensors .* no acceleration"):
            rig.play_axes(_drive(100, 2), accel=True)
        assert rig.play_axes(_drive(100, 2)).accel_m_s2 is None  # a plain play still works
