"""3-D cubic splines through ordered feature points, as linear operators.

A curve's sample points are a linear function of its control points for a
fixed parameterisation, so each curve is baked once into a basis matrix ``B``
(samples x points): ``samples = B @ points`` and, per frame,
``dS = B @ dP`` for the control-point displacements ``dP``. The parameter is
the chord length of the neutral control points; open curves use natural end
conditions, closed curves periodic ones (scipy ``CubicSpline``). About ``M``
samples are spread over the spans in proportion to their chord lengths and
are equidistant within each span, so every control point is a sample and a
mirror-symmetric curve gets mirror-symmetric samples (one global equidistant
grid would not: the upper and lower lip are not equally long).
"""
from __future__ import annotations

import numpy as np

__all__ = ["spline_basis", "chord_parameter", "sample_parameters"]


def chord_parameter(points: np.ndarray, closed: bool) -> np.ndarray:
    """Cumulative chord length of ``points`` (n, 3); closed curves return n + 1 values."""
    P = np.asarray(points, float)
    if closed:
        P = np.vstack([P, P[:1]])
    seg = np.linalg.norm(np.diff(P, axis=0), axis=1)
    # coincident neighbours (CANDIDE's closed neutral mouth) still need increasing knots
    seg = np.maximum(seg, 1e-6 * max(float(seg.max(initial=0.0)), 1e-12))
    return np.concatenate([[0.0], np.cumsum(seg)])


def sample_parameters(points: np.ndarray, closed: bool, samples: int) -> tuple[np.ndarray, np.ndarray]:
    """Sample parameter values and the span index of each (see the module docstring)."""
    t = chord_parameter(points, closed)
    lengths = np.diff(t)
    total = t[-1]
    ts, seg = [], []
    n_spans = len(lengths)
    for i, L in enumerate(lengths):
        k = max(1, int(np.floor(L / total * samples + 0.5)))
        ts.append(t[i] + L * np.arange(k) / k)
        seg.append(np.full(k, i))
    if not closed:
        ts.append(np.array([t[-1]]))
        seg.append(np.array([n_spans - 1]))
    return np.concatenate(ts), np.concatenate(seg)


def spline_basis(points: np.ndarray, closed: bool, samples: int) -> np.ndarray:
    """Basis matrix (samples, n) of the cubic spline through ``points`` (n, 3).

    ``spline_basis(P, closed, M) @ P`` are the M sample points of the curve.
    One point gives the 1 x 1 identity (a point zone).
    """
    from scipy.interpolate import CubicSpline
    n = len(points)
    if n == 1:
        return np.ones((1, 1))
    t = chord_parameter(points, closed)
    ts, _ = sample_parameters(points, closed, samples)
    eye = np.eye(n)
    if closed:
        y = np.vstack([eye, eye[:1]])
        cs = CubicSpline(t, y, bc_type="periodic", axis=0)
    else:
        if n == 2:
            u = ts / t[-1]
            return np.stack([1 - u, u], axis=1)
        cs = CubicSpline(t, eye, bc_type="natural", axis=0)
    B = cs(ts)
    # control points are samples: make them exact (the spline interpolates them)
    B[np.abs(B - np.round(B)).max(axis=1) < 1e-9] = np.round(B[np.abs(B - np.round(B)).max(axis=1) < 1e-9])
    return B
