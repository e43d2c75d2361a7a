"""Smooth 1-D building blocks: Hermite segments, keyframe splines, bumps and smooth noise.

All functions are vectorised over time arrays (seconds, float64).

Example:
    >>> import numpy as np
    >>> t = np.linspace(0, 1, 5)
    >>> np.round(keyframes(t, [0, 1], [0.0, 2.0]), 3).tolist()
    [0.0, 0.312, 1.0, 1.688, 2.0]
"""

from __future__ import annotations

from typing import Sequence

import numpy as np


def hermite(u, p0, m0, p1, m1):
    """Cubic Hermite at ``u`` in [0, 1]; ``m0, m1`` are slopes per unit ``u``.

    Values may carry trailing axes (``p0`` of shape ``(3,)`` with ``u`` of shape ``(n, 1)``).
    """
    u2, u3 = u * u, u * u * u
    return ((2 * u3 - 3 * u2 + 1) * p0 + (u3 - 2 * u2 + u) * m0
            + (-2 * u3 + 3 * u2) * p1 + (u3 - u2) * m1)


def hermite_slope(u, p0, m0, p1, m1):
    """Derivative of :func:`hermite` with respect to ``u``."""
    u2 = u * u
    return ((6 * u2 - 6 * u) * p0 + (3 * u2 - 4 * u + 1) * m0
            + (-6 * u2 + 6 * u) * p1 + (3 * u2 - 2 * u) * m1)


def smoothstep(u):
    """``0`` below 0, ``1`` above 1, C2 quintic in between."""
    u = np.clip(u, 0.0, 1.0)
    return u * u * u * (u * (6 * u - 15) + 10)


def bump(u, peak: float = 0.5):
    """C1 bump on [0, 1], zero with zero slope at both ends, 1 at ``u = peak``."""
    peak = float(np.clip(peak, 0.2, 0.8))
    a, b = (2.0, 2.0 * (1 - peak) / peak) if peak < 0.5 else (2.0 * peak / (1 - peak), 2.0)
    u = np.clip(u, 0.0, 1.0)
    return (u ** a) * ((1 - u) ** b) / ((peak ** a) * ((1 - peak) ** b))


def ease_in(u, end_slope: float = 0.6):
    """0 -> 1 on [0, 1] with slope 0 at 0 and ``end_slope`` (in [0, 3]) at 1: a pivot that
    starts gently and is still turning when it ends (e.g. heel rise up to toe-off)."""
    u = np.clip(np.asarray(u, np.float64), 0.0, 1.0)
    return (3 - end_slope) * u * u + (end_slope - 2) * u * u * u


def ease_out(u, start_slope: float = 0.6):
    """0 -> 1 on [0, 1] with slope ``start_slope`` at 0 and 0 at 1 (e.g. heel strike to flat)."""
    return 1.0 - ease_in(1.0 - np.asarray(u, np.float64), start_slope)


def _pchip_slopes(t: np.ndarray, v: np.ndarray) -> np.ndarray:
    # Fritsch-Carlson: no overshoot between keys, zero slope at the ends and at extrema
    h = np.diff(t)
    d = np.diff(v, axis=0) / h.reshape((-1,) + (1,) * (v.ndim - 1))
    m = np.zeros_like(v)
    if len(t) > 2:
        d0, d1 = d[:-1], d[1:]
        h0 = h[:-1].reshape((-1,) + (1,) * (v.ndim - 1))
        h1 = h[1:].reshape((-1,) + (1,) * (v.ndim - 1))
        w0, w1 = 2 * h1 + h0, h1 + 2 * h0
        same = d0 * d1 > 0
        safe0, safe1 = np.where(same, d0, 1.0), np.where(same, d1, 1.0)
        m[1:-1] = np.where(same, (w0 + w1) / (w0 / safe0 + w1 / safe1), 0.0)
    return m


def keyframes(t, key_times: Sequence[float], key_values, slopes=None) -> np.ndarray:
    """Piecewise-cubic curve through ``(key_times, key_values)``, held flat outside them.

    Args:
        t: ``(n,)`` times.
        key_times: increasing ``(K,)`` times.
        key_values: ``(K, ...)`` values.
        slopes: optional ``(K, ...)`` time derivatives at the keys; monotone (PCHIP) by default.

    Returns:
        ``(n, ...)`` values.
    """
    t = np.asarray(t, np.float64)
    kt = np.asarray(key_times, np.float64)
    kv = np.asarray(key_values, np.float64)
    km = _pchip_slopes(kt, kv) if slopes is None else np.asarray(slopes, np.float64)
    if len(kt) == 1:
        return np.broadcast_to(kv[0], t.shape + kv.shape[1:]).copy()
    i = np.clip(np.searchsorted(kt, t, side="right") - 1, 0, len(kt) - 2)
    h = kt[i + 1] - kt[i]
    u = np.clip((t - kt[i]) / h, 0.0, 1.0)
    shape = (-1,) + (1,) * (kv.ndim - 1)
    u_, h_ = u.reshape(shape), h.reshape(shape)
    return hermite(u_, kv[i], km[i] * h_, kv[i + 1], km[i + 1] * h_)


def smooth_noise(rng: np.random.Generator, t, amplitude: float, shape=(),
                 freq=(0.1, 0.7), terms: int = 3) -> np.ndarray:
    """Smooth random wobble: a sum of ``terms`` sinusoids of random frequency and phase.

    Returns ``(n,) + shape`` values with a peak of at most ``amplitude`` (standard deviation
    about ``amplitude / 2``).
    """
    t = np.asarray(t, np.float64)
    shape = tuple(shape)
    f = rng.uniform(freq[0], freq[1], (terms,) + shape)
    phase = rng.uniform(0, 2 * np.pi, (terms,) + shape)
    w = rng.uniform(0.5, 1.0, (terms,) + shape)
    w = w / w.sum(axis=0)
    tt = t.reshape((1, -1) + (1,) * len(shape))
    waves = np.sin(2 * np.pi * f[:, None] * tt + phase[:, None])
    return amplitude * (w[:, None] * waves).sum(axis=0)
