"""Rolling per-vehicle windows of centrality curves, and the indicators computed on them.

:class:`RollingWindow` keeps, for every vehicle present, the last ``length`` samples of a
few named channels in ring buffers (numpy, one row per vehicle slot). A vehicle's slot
is freed when it leaves, so memory follows the vehicles present.
:func:`cmetric_indicators` turns windows of degree and closeness into CMetric's
indicators; it is shared by the fast path and the networkx reference.
"""

from __future__ import annotations

import functools

import numpy as np
from scipy.signal import savgol_filter


class RollingWindow:
    """Ring buffers of ``length`` samples per vehicle for the named ``channels``."""

    def __init__(self, length: int, channels: tuple[str, ...], capacity: int = 256) -> None:
        if length < 2:
            raise ValueError("a window needs at least two samples")
        self.length = length
        self.step = -1  # index of the newest sample
        self._slot: dict[str, int] = {}
        self._free: list[int] = []
        self._count = np.zeros(capacity, dtype=np.int64)  # samples held per slot
        self._data = {c: np.zeros((capacity, length)) for c in channels}

    def align(self, ids: tuple[str, ...]) -> tuple[np.ndarray, list[int]]:
        """Start a new sample for the vehicles ``ids``: slots aligned with ``ids``, and the
        slots of vehicles that are gone (freed; a new vehicle may reuse one at once)."""
        self.step += 1
        present = set(ids)
        gone = [self._slot.pop(vid) for vid in [v for v in self._slot if v not in present]]
        for slot in gone:
            self._count[slot] = 0
            self._free.append(slot)
        slots = np.empty(len(ids), dtype=np.int64)
        for k, vid in enumerate(ids):
            slot = self._slot.get(vid)
            if slot is None:
                slot = self._free.pop() if self._free else self._grow()
                self._slot[vid] = slot
            slots[k] = slot
        return slots, gone

    def _grow(self) -> int:
        old = len(self._count)
        self._count = np.concatenate([self._count, np.zeros(old, dtype=np.int64)])
        for name, arr in self._data.items():
            self._data[name] = np.concatenate([arr, np.zeros_like(arr)])
        self._free.extend(range(2 * old - 1, old, -1))
        return old

    def push(self, slots: np.ndarray, **values: np.ndarray) -> None:
        """Write this step's sample of each channel for ``slots``."""
        col = self.step % self.length
        for name, v in values.items():
            self._data[name][slots, col] = v
        self._count[slots] += 1

    def window(self, slots: np.ndarray, channel: str) -> tuple[np.ndarray, np.ndarray]:
        """Chronological samples (rows = ``slots``, oldest first) and a validity mask; the
        invalid leading samples of a short history are filled with its oldest valid one."""
        L = self.length
        order = (self.step + 1 + np.arange(L)) % L  # oldest ... newest column
        values = self._data[channel][slots][:, order]
        n = np.minimum(self._count[slots], L)
        valid = np.arange(L)[None, :] >= (L - n)[:, None]
        first = np.clip(L - n, 0, L - 1)
        oldest = values[np.arange(len(slots)), first]
        values = np.where(valid, values, oldest[:, None])
        return values, valid

    def samples(self, slots: np.ndarray) -> np.ndarray:
        return np.minimum(self._count[slots], self.length)


def masked_slope(y: np.ndarray, valid: np.ndarray, dt: float) -> np.ndarray:
    """Least-squares slope of each row of ``y`` over its valid samples [units per s]."""
    t = np.arange(y.shape[1]) * dt
    w = valid.astype(float)
    n = w.sum(axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):
        t_mean = (w * t).sum(axis=1) / n
        y_mean = (w * y).sum(axis=1) / n
        dt_ = t[None, :] - t_mean[:, None]
        num = (w * dt_ * (y - y_mean[:, None])).sum(axis=1)
        den = (w * dt_**2).sum(axis=1)
        slope = num / den
    return np.where(n >= 2, np.nan_to_num(slope), 0.0)


def smooth(y: np.ndarray, samples: int) -> np.ndarray:
    """Savitzky-Golay smoothing along each row (quadratic, ``samples`` long, odd)."""
    samples = min(samples, y.shape[1])
    if samples % 2 == 0:
        samples -= 1
    if samples < 3 or len(y) == 0:
        return y
    return y @ _savgol_matrix(y.shape[1], samples).T


@functools.cache
def _savgol_matrix(length: int, samples: int) -> np.ndarray:
    """The filter is linear: its matrix, from filtering the identity once (edges fitted
    as scipy's ``mode="interp"`` does)."""
    return savgol_filter(np.eye(length), samples, polyorder=2, axis=0, mode="interp")


def sign_flips(rate: np.ndarray, noise: float) -> np.ndarray:
    """Per row, how often the sign of ``rate`` flips, ignoring entries with |rate| <= noise."""
    s = np.where(np.abs(rate) > noise, np.sign(rate), 0.0)
    if s.shape[1] < 2:
        return np.zeros(len(s))
    idx = np.where(s != 0, np.arange(s.shape[1])[None, :], 0)
    np.maximum.accumulate(idx, axis=1, out=idx)
    filled = np.take_along_axis(s, idx, axis=1)  # last non-zero sign so far
    return ((filled[:, 1:] * filled[:, :-1]) < 0).sum(axis=1).astype(float)


def cmetric_indicators(
    degree: np.ndarray,
    degree_valid: np.ndarray,
    closeness: np.ndarray,
    closeness_valid: np.ndarray,
    speed_ratio: np.ndarray,
    speed_ratio_valid: np.ndarray,
    dt: float,
    smoothing_samples: int,
    closeness_noise_per_s: float,
    overspeed_threshold: float,
) -> dict[str, np.ndarray]:
    """CMetric's indicators over rolling windows (rows = vehicles, columns = samples).

    - ``overtaking``: slope of degree-with-memory, i.e. new slower neighbours per second;
    - ``overspeeding``: how far the fastest sample's speed / limit exceeds the threshold
      (samples where the limit is unknown, e.g. inside junctions, are NaN and skipped);
    - ``closeness_trend``: positive slope of closeness [1/s];
    - ``lane_change``: the largest |d closeness / dt| [1/s];
    - ``weaving``: sign changes of d closeness / dt above the noise, times its mean size [1/s].
    """
    overtaking = np.maximum(masked_slope(degree, degree_valid, dt), 0.0)
    c = smooth(closeness, smoothing_samples)
    trend = np.maximum(masked_slope(c, closeness_valid, dt), 0.0)
    rate = np.diff(c, axis=1) / dt
    rate_valid = closeness_valid[:, 1:] & closeness_valid[:, :-1]
    rate = np.where(rate_valid, rate, 0.0)
    size = np.abs(rate)
    lane_change = size.max(axis=1) if rate.shape[1] else np.zeros(len(c))
    n_rate = rate_valid.sum(axis=1)
    mean_size = np.where(n_rate > 0, size.sum(axis=1) / np.maximum(n_rate, 1), 0.0)
    weaving = sign_flips(rate, closeness_noise_per_s) * mean_size
    ratio = np.where(speed_ratio_valid & ~np.isnan(speed_ratio), speed_ratio, -np.inf)
    top = ratio.max(axis=1) if ratio.shape[1] else np.full(len(ratio), -np.inf)
    overspeeding = np.maximum(np.where(np.isfinite(top), top, 0.0) - overspeed_threshold, 0.0)
    return {
        "overtaking": overtaking,
        "overspeeding": overspeeding,
        "closeness_trend": trend,
        "lane_change": lane_change,
        "weaving": weaving,
    }
