"""Record readers (AT2, CSV) and the shaping filter."""

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

from ehst.control.records import (
    quintic_pieces,
    read_at2,
    read_csv_record,
    read_record,
    shaped_displacement,
)
from ehst.control.validation import RecordError

DATA = "tests/data/elcentro-1940/"
G = 9.80665


@pytest.mark.parametrize("name,npts,first,last", [
    ("RSN6_IMPVALL.I_I-ELC180-hor1.AT2", 5372, 0.9984852e-03, -0.1790158e-03),
    ("RSN6_IMPVALL.I_I-ELC270-hor2.AT2", 5346, -0.9429229e-03, 0.8012335e-03),
    ("RSN6_IMPVALL.I_I-ELC-UP.AT2", 5378, -0.8338791e-03, 0.5079951e-04),
], ids=["ELC180", "ELC270", "UP"])
def test_el_centro_at2(name, npts, first, last):
    accel, dt = read_at2(DATA + name)
    assert accel.size == npts
    assert dt == pytest.approx(0.01, rel=1e-12)
    # values copied from the file (in g) times standard gravity
    assert_allclose(accel[0], first * G, rtol=1e-12)
    assert_allclose(accel[-1], last * G, rtol=1e-12)


HEADER = ["PEER NGA STRONG MOTION DATABASE RECORD", "test", "ACCELERATION IN G"]


def _write(tmp_path, lines, name="bad.AT2"):
    path = tmp_path / name
    path.write_text("\n".join(lines) + "\n")
    return path


@pytest.mark.parametrize("lines,match", [
    (HEADER, r"line 4: file ends inside the 4-line header"),
    (HEADER + ["NPTS 3 DT 0.01", "1 2 3"], r"line 4: expected 'NPTS="),
    (HEADER + ["NPTS=   4, DT=   .0100 SEC,", "1 2 3", "4 x"], r"line 6: 'x' is not a number"),
    (HEADER + ["NPTS=   4, DT=   .0100 SEC,", "1 2 3"], r"line 6: file ends after 3 values"),
    (HEADER + ["NPTS=   2, DT=   .0100 SEC,", "1 2", "3"], r"line 6: more values than NPTS"),
    (HEADER + ["NPTS=   2, DT=   0 SEC,", "1 2"], r"line 4: need NPTS >= 2 and DT > 0"),
    (HEADER + ["NPTS=   2, DT=   .01 SEC,", "1 nan"], r"line 5: non-finite"),
], ids=["short-header", "no-npts", "bad-token", "too-few", "too-many", "zero-dt", "nan"])
def test_malformed_at2_names_file_and_line(tmp_path, lines, match):
    path = _write(tmp_path, lines)
    with pytest.raises(RecordError, match=match) as info:
        read_at2(path)
    assert str(path) in str(info.value)
    assert isinstance(info.value, ValueError)


def test_missing_file():
    with pytest.raises(RecordError, match="cannot read"):
        read_record("tests/data/no-such-record.AT2")


def test_csv_record(tmp_path):
    path = _write(tmp_path, ["# comment", "time_s, accel_m_s2", "0.0, 1.5", "0.005, -2.0",
                             "", "0.010, 0.25"], "rec.csv")
    accel, dt = read_record(path)
    assert_allclose(accel, [1.5, -2.0, 0.25])
    assert dt == pytest.approx(0.005)


@pytest.mark.parametrize("lines,match", [
    (["t,a", "0,1", "0.01,2", "0.03,3"], r"line 4: non-uniform time step"),
    (["0,1", "0,2"], r"line 2: time 0.0 does not increase"),
    (["0,1", "0.01,2,3"], r"line 2: expected two finite numbers"),
    (["0,1", "0.01,abc"], r"line 2: expected two numbers"),
    (["t,a", "0,1"], r"line 3: need at least two samples"),
], ids=["uneven", "not-increasing", "three-columns", "text", "one-sample"])
def test_malformed_csv_names_the_line(tmp_path, lines, match):
    path = _write(tmp_path, lines, "bad.csv")
    with pytest.raises(RecordError, match=match):
        read_csv_record(path)


def test_shaping_double_integrates_a_burst():
    dt, f = 0.01, 2.0
    t = np.arange(0.0, 10.0, dt)
    w = 2 * math.pi * f
    envelope = np.sin(math.pi * t / 10.0) ** 2  # Hann window: zero value and slope at ends
    accel = envelope * np.sin(w * t)
    disp = shaped_displacement(accel, dt, highpass=0.1, lead_in=1.0, tail=2.0)
    assert disp.size == 100 + t.size + 200
    core = disp[100:100 + t.size]
    # x'' = e sin(wt) is solved by x = -e sin/w^2 - 2 e' cos/w^3 up to terms of order
    # 3 e''/w^4 (0.4 % of the peak here); the 0.1 Hz high-pass changes 2 Hz by 6e-6 but
    # turns the small net velocity of the burst into a slow ramp (zero phase: half before,
    # half after), ~1 % of the peak: 2 % of the peak bounds the sum
    d_envelope = (math.pi / 10.0) * np.sin(2 * math.pi * t / 10.0)
    expected = -accel / w**2 - 2 * d_envelope * np.cos(w * t) / w**3
    assert_allclose(core, expected, rtol=0, atol=0.02 / w**2)
    assert np.abs(disp[-50:]).max() < 0.01 / w**2  # back at rest after the burst


def test_shaping_removes_a_constant_offset():
    dt = 0.01
    accel = np.full(2000, 0.05)  # a baseline offset: direct integration drifts as t^2
    disp = shaped_displacement(accel, dt, highpass=0.2, lead_in=0.0, tail=5.0)
    drift = 0.5 * 0.05 * 20.0**2  # 10 m if integrated directly
    assert np.abs(disp).max() < 0.01 * drift


def test_quintic_pieces_interpolate():
    y = np.sin(np.arange(50) * 0.3)
    pp = quintic_pieces(y, 0.01)
    assert_allclose(pp(np.arange(50) * 0.01), y, atol=1e-12)
