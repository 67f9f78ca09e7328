"""Servo-rate joint tables: resampling checked against a finer plan, units, names, safe writes."""

import math

import numpy as np
import pytest

from bipedlab.errors import ParameterError
from bipedlab.export import (
    planned_series,
    read_joint_table,
    resample_joints,
    write_joint_table,
)
from bipedlab.lipm.pattern import plan_walk
from bipedlab.lipm.profile import robot_profile


@pytest.fixture(scope="module")
def servo():
    return robot_profile("op3").export  # the OP3's shipped profile names its Dynamixel


@pytest.fixture(scope="module")
def table(op3_pattern):
    return resample_joints(planned_series(op3_pattern))  # default: 8 ms, rad


def test_rows_every_8_ms_equal_the_pattern_where_sample_times_coincide(table, op3_pattern):
    assert table.period == 0.008 and table.joint_names == op3_pattern.joint_names
    np.testing.assert_allclose(np.diff(table.time), 0.008, atol=1e-15)
    assert table.time[-1] <= op3_pattern.duration < table.time[-1] + 0.008
    # Every 40 ms a servo cycle falls on a 100 Hz pattern sample: the spline passes through it.
    k = np.flatnonzero(np.abs(table.time / 0.04 - np.rint(table.time / 0.04)) < 1e-9)
    assert len(k) == 107
    rows = np.rint(table.time[k] * 100).astype(int)
    np.testing.assert_allclose(table.values[k], op3_pattern.joint_angles[rows], atol=1e-12)


def test_between_samples_it_matches_the_same_walk_planned_at_1_khz(table, op3_pattern):
    fine = plan_walk("op3", distance=0.5, rate=1000.0)
    np.testing.assert_allclose(fine.joint_angles[::10], op3_pattern.joint_angles, atol=1e-12)
    rows = np.rint(table.time * 1000).astype(int)
    err = np.abs(table.values - fine.joint_angles[rows]).max()
    p = op3_pattern
    linear = np.column_stack(
        [np.interp(table.time, p.time, p.joint_angles[:, j]) for j in range(12)]
    )
    assert err < 5e-5  # rad (measured 1.1e-5)
    assert err < 0.05 * np.abs(linear - fine.joint_angles[rows]).max()  # linear: 1.8e-3 rad


def test_units_degrees_and_dynamixel_ticks(op3_pattern, table, servo):
    series = planned_series(op3_pattern)
    deg = resample_joints(series, units="deg")
    np.testing.assert_allclose(deg.values, np.degrees(table.values), rtol=1e-15)
    ticks = resample_joints(series, units="ticks", servo=servo)
    assert ticks.values.dtype.kind == "i"
    assert servo.to_ticks([0.0, math.pi / 2, -math.pi / 2, -math.pi]).tolist() == [
        2048,
        3072,
        1024,
        0,
    ]
    assert np.max(np.abs(ticks.radians() - table.values)) <= math.pi / 4096 + 1e-12  # half a tick
    with pytest.raises(ParameterError, match="0 .. 4095"):
        servo.to_ticks([math.pi])  # 4096: one turn, beyond the goal-position range
    af10 = planned_series(plan_walk("af10", distance=0.3))
    with pytest.raises(ParameterError, match="names no servo"):
        resample_joints(af10, units="ticks")
    with pytest.raises(ParameterError, match="period"):
        resample_joints(series, period=0.0)


def test_csv_round_trip_header_and_safe_overwrite(op3_pattern, tmp_path, servo):
    series = planned_series(op3_pattern)
    path = tmp_path / "walk_ticks.csv"
    ticks = resample_joints(series, units="ticks", servo=servo)
    write_joint_table(ticks, path)
    lines = path.read_text().splitlines()
    assert lines[0] == (
        "# bipedlab joint table v1 robot=op3 source=planned period=0.008 units=ticks"
        " servo=Dynamixel_XM430-W350 ticks_per_rev=4096 center=2048 lowest=0 highest=4095"
    )
    assert lines[1].split(",") == ["time", *op3_pattern.joint_names]
    assert lines[2].startswith("0,2048,2048,")  # standing: yaw and roll at the centre tick
    back = read_joint_table(path)  # the servo's units come back from the file itself
    assert back.servo == servo
    np.testing.assert_array_equal(back.values, ticks.values)
    np.testing.assert_allclose(back.time, ticks.time, atol=1e-12)
    rad = resample_joints(series)
    write_joint_table(rad, path)  # ours: replaced
    np.testing.assert_array_equal(read_joint_table(path).values, rad.values)  # 17 digits: exact
    other = tmp_path / "notes.csv"
    other.write_text("time,a\n0,1\n")
    with pytest.raises(ParameterError, match="bipedlab did not write it"):
        write_joint_table(rad, other)
    assert other.read_text() == "time,a\n0,1\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["notes.csv", "walk_ticks.csv"]


def test_measured_table_resamples_the_control_ticks(af10_walk):
    from bipedlab.export import measured_series

    pattern, report = af10_walk
    tab = resample_joints(measured_series(report, pattern.joint_names), period=0.008)
    tr = report.trace
    # 8 ms is every second 4 ms control tick: the spline returns those samples.
    np.testing.assert_allclose(tab.values, tr.joint_angles[::2][: len(tab.time)], atol=1e-12)
