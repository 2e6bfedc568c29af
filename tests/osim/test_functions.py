"""OpenSim's functions of a coordinate: analytic truths, and OpenSim's own values where the peers extra is installed."""

from __future__ import annotations

import numpy as np
import pytest

from bonepose.osim.functions import Constant, Linear, Multiplier, PiecewiseLinear, Polynomial, Spline


def test_spline_through_a_cubic_is_the_cubic() -> None:
    """The end conditions match third derivatives of the end cubics, so data from one cubic give that cubic back,
    even on uneven knots; outside, the end tangent."""
    cubic = np.poly1d([0.7, -1.2, 0.3, 2.0])
    x = np.array([-1.0, -0.3, 0.2, 1.1, 1.5, 2.6])
    s = Spline(tuple(x), tuple(cubic(x)))
    u = np.linspace(-1.0, 2.6, 301)
    assert np.allclose(s.value(u), cubic(u), atol=1e-12)
    assert np.allclose(s.derivative(u), cubic.deriv()(u), atol=1e-11)
    slope = cubic.deriv()(2.6)
    assert np.allclose(s.value(np.array([3.6])), cubic(2.6) + slope, atol=1e-11)
    assert np.allclose(s.derivative(np.array([-5.0])), cubic.deriv()(-1.0), atol=1e-11)


def test_spline_knots_two_and_three_points() -> None:
    x, y = (0.0, 1.0, 3.0), (1.0, 3.0, 2.0)
    s = Spline(x, y)
    assert np.allclose(s.value(np.array(x)), y, atol=1e-14)
    line = Spline((0.0, 2.0), (1.0, 5.0))
    assert np.allclose(line.value(np.array([-1.0, 1.0, 3.0])), [-1.0, 3.0, 7.0])
    u = np.linspace(0.01, 2.99, 50)
    h = 1e-6
    assert np.allclose(s.derivative(u), (s.value(u + h) - s.value(u - h)) / (2 * h), atol=1e-6)


def test_the_simple_functions() -> None:
    u = np.array([-2.0, 0.0, 0.5, 3.0])
    assert np.array_equal(Constant(0.3).value(u), np.full(4, 0.3))
    assert np.array_equal(Constant(0.3).derivative(u), np.zeros(4))
    assert np.allclose(Linear(2.0, -1.0).value(u), 2 * u - 1)
    assert np.allclose(Polynomial((2.0, 3.0, 5.0)).value(u), 2 * u**2 + 3 * u + 5)
    assert np.allclose(Polynomial((2.0, 3.0, 5.0)).derivative(u), 4 * u + 3)
    assert np.allclose(Multiplier(Linear(2.0, -1.0), 1.5).derivative(u), 3.0)
    pl = PiecewiseLinear((0.0, 1.0, 2.5, 4.0), (0.0, 2.0, 1.0, 3.0))
    assert np.allclose(pl.value(np.array([-1.0, 0.5, 3.0, 5.0])), [-2.0, 1.0, 5 / 3, 13 / 3])
    assert np.allclose(pl.derivative(np.array([-1.0, 0.5, 5.0])), [2.0, 2.0, 4 / 3])


def test_spline_and_piecewise_linear_equal_opensims() -> None:
    osim = pytest.importorskip("opensim", reason="the peers extra is not installed")
    rng = np.random.default_rng(3)
    for n in (2, 3, 4, 7, 13):
        x = np.sort(rng.uniform(-2, 2, n)) + np.arange(n) * 0.05
        y = rng.normal(size=n)
        theirs = osim.SimmSpline()
        pl = osim.PiecewiseLinearFunction()
        for a, b in zip(x, y, strict=True):
            theirs.addPoint(float(a), float(b))
            pl.addPoint(float(a), float(b))
        u = np.concatenate([rng.uniform(x[0] - 1, x[-1] + 1, 40), x])
        ours = Spline(tuple(x), tuple(y))
        ref = np.array([theirs.calcValue(osim.Vector([float(v)])) for v in u])
        h = 1e-6  # OpenSim's own derivative takes a std::vector whose SWIG type depends on import order: its slope
        dref = np.array(
            [(theirs.calcValue(osim.Vector([float(v) + h])) - theirs.calcValue(osim.Vector([float(v) - h]))) / (2 * h)
             for v in u]
        )  # fmt: skip
        assert np.allclose(ours.value(u), ref, rtol=0, atol=1e-12), n
        off_knots = np.min(np.abs(u[:, None] - x[None]), axis=1) > 1e-4
        assert np.allclose(ours.derivative(u)[off_knots], dref[off_knots], rtol=0, atol=1e-6), n
        if n >= 2:
            pref = np.array([pl.calcValue(osim.Vector([float(v)])) for v in u])
            assert np.allclose(PiecewiseLinear(tuple(x), tuple(y)).value(u), pref, rtol=0, atol=1e-12), n
