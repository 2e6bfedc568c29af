"""The functions of one variable that OpenSim models use to drive a joint's axes and couple coordinates.

Each is evaluated on arrays of any shape (a coordinate over frames), with its first derivative for the Jacobians:

- :class:`Constant` (``<Constant>``), :class:`Linear` (``<LinearFunction>``: coefficients slope then intercept),
  :class:`Polynomial` (``<PolynomialFunction>``: coefficients from the highest power down), :class:`Multiplier`
  (``<MultiplierFunction>``: an inner function times ``scale``);
- :class:`PiecewiseLinear` (``<PiecewiseLinearFunction>``): straight lines between the points, and beyond the ends the
  end segments' lines continued;
- :class:`Spline` (``<SimmSpline>`` and ``<NaturalCubicSpline>``, which OpenSim builds alike): the cubic spline of
  Forsythe, Malcolm & Moler (*Computer Methods for Mathematical Computations*, 1977, routine SPLINE), whose end
  conditions match the third derivative at each end to that of the cubic through the four points nearest it (with
  three points, a zero third derivative; with two, a line); beyond the ends, the line of the end slope.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Protocol

import numpy as np
from numpy.typing import NDArray

__all__ = ["Constant", "Function", "Linear", "Multiplier", "PiecewiseLinear", "Polynomial", "Spline", "TINY_STEP"]

Array = NDArray[np.float64]

#: The smallest knot step a spline divides by (OpenSim's floor for repeated abscissae).
TINY_STEP = 1e-7


class Function(Protocol):
    """A function of one coordinate: values and first derivatives, elementwise, in the argument's shape."""

    def value(self, x: Array) -> Array: ...

    def derivative(self, x: Array) -> Array: ...


@dataclass(frozen=True)
class Constant:
    c: float

    def value(self, x: Array) -> Array:
        return np.full(np.shape(x), self.c)

    def derivative(self, x: Array) -> Array:
        return np.zeros(np.shape(x))


@dataclass(frozen=True)
class Linear:
    slope: float
    intercept: float

    def value(self, x: Array) -> Array:
        return self.slope * np.asarray(x, dtype=np.float64) + self.intercept

    def derivative(self, x: Array) -> Array:
        return np.full(np.shape(x), self.slope)


@dataclass(frozen=True)
class Polynomial:
    """``coefficients[0] x^n + … + coefficients[n]``."""

    coefficients: tuple[float, ...]

    def value(self, x: Array) -> Array:
        return np.polyval(np.array(self.coefficients), np.asarray(x, dtype=np.float64))

    def derivative(self, x: Array) -> Array:
        c = np.array(self.coefficients, dtype=np.float64)
        if len(c) < 2:
            return np.zeros(np.shape(x))
        return np.asarray(np.polyval(np.polyder(c), np.asarray(x, dtype=np.float64)), dtype=np.float64)


@dataclass(frozen=True)
class Multiplier:
    inner: Function
    scale: float

    def value(self, x: Array) -> Array:
        return self.scale * self.inner.value(x)

    def derivative(self, x: Array) -> Array:
        return self.scale * self.inner.derivative(x)


@dataclass(frozen=True)
class PiecewiseLinear:
    x: tuple[float, ...]
    y: tuple[float, ...]

    def _segment(self, x: Array) -> tuple[NDArray[np.intp], Array, Array]:
        xs, ys = np.array(self.x), np.array(self.y)
        k = np.clip(np.searchsorted(xs, x, side="right") - 1, 0, len(xs) - 2)
        slope = (ys[k + 1] - ys[k]) / (xs[k + 1] - xs[k])
        return k, xs, slope

    def value(self, x: Array) -> Array:
        x = np.asarray(x, dtype=np.float64)
        k, xs, slope = self._segment(x)
        return np.array(self.y)[k] + slope * (x - xs[k])

    def derivative(self, x: Array) -> Array:
        return self._segment(np.asarray(x, dtype=np.float64))[2]


def spline_coefficients(x: Array, y: Array) -> tuple[Array, Array, Array]:
    """(b, c, d), each (n,): on ``[x[k], x[k+1]]`` the spline is ``y[k] + b[k] t + c[k] t² + d[k] t³`` with
    ``t = u − x[k]`` (see the module); ``b[n-1]`` is the slope at the last knot."""
    n = len(x)
    h = np.maximum(TINY_STEP, np.diff(x))
    if n == 2:
        s = (y[1] - y[0]) / h[0]
        return np.array([s, s]), np.zeros(2), np.zeros(2)
    slope = np.diff(y) / h
    # The second derivatives / 6 (sigma) solve a tridiagonal system: interior rows h[i-1], 2 (h[i-1] + h[i]), h[i]
    # against the slopes' differences; the end rows match third divided differences.
    diag = np.empty(n)
    diag[1:-1] = 2.0 * (h[:-1] + h[1:])
    diag[0], diag[-1] = -h[0], -h[-1]
    rhs = np.zeros(n)
    rhs[1:-1] = np.diff(slope)
    if n > 3:
        third_first = rhs[2] / max(TINY_STEP, x[3] - x[1]) - rhs[1] / max(TINY_STEP, x[2] - x[0])
        third_last = rhs[-2] / max(TINY_STEP, x[-1] - x[-3]) - rhs[-3] / max(TINY_STEP, x[-2] - x[-4])
        rhs[0] = third_first * h[0] ** 2 / max(TINY_STEP, x[3] - x[0])
        rhs[-1] = -third_last * h[-1] ** 2 / max(TINY_STEP, x[-1] - x[-4])
    off = h  # off-diagonal of row i and i + 1
    for i in range(1, n):  # elimination (n is a spline's knot count: tens)
        t = off[i - 1] / diag[i - 1]
        diag[i] -= t * off[i - 1]
        rhs[i] -= t * rhs[i - 1]
    sigma = np.empty(n)
    sigma[-1] = rhs[-1] / diag[-1]
    for i in range(n - 2, -1, -1):
        sigma[i] = (rhs[i] - off[i] * sigma[i + 1]) / diag[i]
    b = np.empty(n)
    b[:-1] = slope - h * (sigma[1:] + 2.0 * sigma[:-1])
    b[-1] = slope[-1] + h[-1] * (sigma[-2] + 2.0 * sigma[-1])
    d = np.empty(n)
    d[:-1] = (sigma[1:] - sigma[:-1]) / h
    d[-1] = d[-2]
    return b, 3.0 * sigma, d


@dataclass(frozen=True)
class Spline:
    """OpenSim's ``SimmSpline`` / ``NaturalCubicSpline`` through ``(x, y)`` (see the module)."""

    x: tuple[float, ...]
    y: tuple[float, ...]
    _coef: tuple[Array, Array, Array] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "_coef", spline_coefficients(np.array(self.x), np.array(self.y)))

    def _parts(self, u: Array) -> tuple[Array, NDArray[np.intp], Array, NDArray[np.bool_], NDArray[np.bool_]]:
        xs = np.array(self.x)
        u = np.asarray(u, dtype=np.float64)
        k = np.clip(np.searchsorted(xs, u, side="right") - 1, 0, len(xs) - 2)
        return u, k, u - xs[k], u < xs[0], u > xs[-1]

    def value(self, u: Array) -> Array:
        b, c, d = self._coef
        ys, xs = np.array(self.y), np.array(self.x)
        u, k, t, below, above = self._parts(u)
        v = ys[k] + t * (b[k] + t * (c[k] + t * d[k]))
        v = np.where(below, ys[0] + (u - xs[0]) * b[0], v)
        return np.where(above, ys[-1] + (u - xs[-1]) * b[-1], v)

    def derivative(self, u: Array) -> Array:
        b, c, d = self._coef
        u, k, t, below, above = self._parts(u)
        v = b[k] + t * (2.0 * c[k] + 3.0 * t * d[k])
        return np.where(below, b[0], np.where(above, b[-1], v))
