"""Monotone piecewise-cubic Hermite interpolation (Fritsch–Carlson), in numpy.

The target-selection model joins one knot per segment and parameter with this
interpolant (DESIGN §5.2): it passes through every knot, is C¹, and never
overshoots (between two knots the curve stays within their values), so a
closure knot pair at ``lip_open ≤ 0`` gives a flat closed stretch. Same
derivative rule as ``scipy.interpolate.PchipInterpolator``, without scipy.
"""
from __future__ import annotations

import numpy as np

__all__ = ["pchip_slopes", "pchip"]


def pchip_slopes(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Knot derivatives, shape like ``y`` (knots along axis 0).

    Interior: weighted harmonic mean of the neighbouring secants (0 where they
    differ in sign or one is 0); ends: the one-sided three-point formula, limited
    so the end segment stays monotone.
    """
    x = np.asarray(x, dtype=np.float64)
    y = np.asarray(y, dtype=np.float64)
    n = x.shape[0]
    if n < 2:
        return np.zeros_like(y)
    h = np.diff(x)
    shape = (-1,) + (1,) * (y.ndim - 1)
    hh = h.reshape(shape)
    delta = np.diff(y, axis=0) / hh
    d = np.zeros_like(y)
    if n == 2:
        d[0] = d[1] = delta[0]
        return d
    w1 = (2 * hh[1:] + hh[:-1])
    w2 = (hh[1:] + 2 * hh[:-1])
    dl, dr = delta[:-1], delta[1:]
    same = (np.sign(dl) * np.sign(dr)) > 0
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):  # tiny secants -> slope 0
        hm = (w1 + w2) / (w1 / dl + w2 / dr)
    d[1:-1] = np.where(same, hm, 0.0)
    d[0] = _end_slope(h[0], h[1], delta[0], delta[1])
    d[-1] = _end_slope(h[-1], h[-2], delta[-1], delta[-2])
    return d


def _end_slope(h0: float, h1: float, m0: np.ndarray, m1: np.ndarray) -> np.ndarray:
    d = ((2 * h0 + h1) * m0 - h0 * m1) / (h0 + h1)
    d = np.where(np.sign(d) != np.sign(m0), 0.0, d)
    return np.where((np.sign(m0) != np.sign(m1)) & (np.abs(d) > np.abs(3 * m0)), 3 * m0, d)


def pchip(x: np.ndarray, y: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Evaluate the monotone cubic through knots ``(x, y)`` at ``t``.

    Parameters
    ----------
    x : (k,) strictly increasing knot positions (any unit, e.g. seconds).
    y : (k,) or (k, P) knot values.
    t : (n,) evaluation positions; outside ``[x[0], x[-1]]`` the end values are held.

    Returns
    -------
    (n,) or (n, P) float64.
    """
    x = np.asarray(x, dtype=np.float64)
    y = np.asarray(y, dtype=np.float64)
    t = np.asarray(t, dtype=np.float64)
    if x.ndim != 1 or x.shape[0] != y.shape[0]:
        raise ValueError(f"knots: x has shape {x.shape}, y has {y.shape}")
    if x.shape[0] == 0:
        raise ValueError("pchip needs at least one knot")
    if x.shape[0] == 1:
        return np.broadcast_to(y[0], t.shape + y.shape[1:]).copy()
    if np.any(np.diff(x) <= 0):
        raise ValueError("knot positions must be strictly increasing")
    d = pchip_slopes(x, y)
    tc = np.clip(t, x[0], x[-1])
    i = np.clip(np.searchsorted(x, tc, side="right") - 1, 0, x.shape[0] - 2)
    h = x[i + 1] - x[i]
    s = (tc - x[i]) / h
    shape = (-1,) + (1,) * (y.ndim - 1)
    s = s.reshape(shape)
    hh = h.reshape(shape)
    s2, s3 = s * s, s * s * s
    h00 = 2 * s3 - 3 * s2 + 1
    h10 = s3 - 2 * s2 + s
    h01 = -2 * s3 + 3 * s2
    h11 = s3 - s2
    return h00 * y[i] + h10 * hh * d[i] + h01 * y[i + 1] + h11 * hh * d[i + 1]
