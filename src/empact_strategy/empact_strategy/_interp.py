"""Scalar linear interpolation on fixed tables, without numpy's per-call overhead (strategy hot path)."""

from __future__ import annotations

from bisect import bisect_right
from collections.abc import Iterable

__all__ = ["Table"]


class Table:
    """y(x) by linear interpolation on ascending knots ``xs``, held constant outside (as ``np.interp``)."""

    __slots__ = ("n", "xs", "ys")

    def __init__(self, xs: Iterable[float], ys: Iterable[float]) -> None:
        self.xs = [float(x) for x in xs]
        self.ys = [float(y) for y in ys]
        self.n = len(self.xs)
        if self.n < 2 or self.n != len(self.ys) or any(b <= a for a, b in zip(self.xs, self.xs[1:], strict=False)):
            raise ValueError("Table needs >= 2 strictly ascending knots and as many values")

    def __call__(self, x: float) -> float:
        xs = self.xs
        if x <= xs[0]:
            return self.ys[0]
        if x >= xs[-1]:
            return self.ys[-1]
        i = bisect_right(xs, x) - 1
        x0 = xs[i]
        y0 = self.ys[i]
        return y0 + (self.ys[i + 1] - y0) * (x - x0) / (xs[i + 1] - x0)
