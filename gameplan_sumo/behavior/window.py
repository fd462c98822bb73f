"""Rolling per-vehicle windows of centrality curves, and the indicators computed on them.

:class:`RollingWindow` keeps, for every vehicle present, the last ``length`` samples of a
few named channels in ring buffers (numpy, one row per vehicle slot). A vehicle's slot
is freed when it leaves, so memory follows the vehicles present.
:func:`cmetric_indicators` turns windows of degree and closeness into CMetric's
indicators, with the arithmetic of the plain per-curve forms (:func:`masked_slope`) done
once per mask and row maxima taken column by column: the same values to the last bit.
"""

from __future__ import annotations

import functools

import numpy as np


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
        slot_of = self._slot
        got = list(map(slot_of.get, ids))
        new = got.count(None)
        present = set(ids)
        gone: list[int] = []
        if len(got) - new < len(slot_of) or len(present) < len(ids):  # some have left
            gone = [slot_of.pop(vid) for vid in [v for v in slot_of if v not in present]]
            for slot in gone:
                self._count[slot] = 0
                self._free.append(slot)
        if new:
            for k, vid in enumerate(ids):
                if got[k] is None:
                    slot = slot_of.get(vid)  # an id given twice gets one slot
                    if slot is None:
                        slot = self._free.pop() if self._free else self._grow()
                        slot_of[vid] = slot
                    got[k] = slot
        return np.array(got, dtype=np.int64), gone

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

    def windows(
        self, slots: np.ndarray, channels: tuple[str, ...]
    ) -> tuple[list[np.ndarray], np.ndarray]:
        """:meth:`window` of several channels, sharing one validity mask (all channels are
        pushed together)."""
        L = self.length
        oldest = (self.step + 1) % L  # column of the oldest sample
        n = np.minimum(self._count[slots], L)
        valid = np.arange(L)[None, :] >= (L - n)[:, None]
        out = []
        for c in channels:
            rows = self._data[c].take(slots, axis=0)
            out.append(np.concatenate((rows[:, oldest:], rows[:, :oldest]), axis=1))
        if not valid.all():  # short histories: fill with the oldest valid sample
            first = np.clip(L - n, 0, L - 1)
            rows = np.arange(len(slots))
            out = [np.where(valid, v, v[rows, first][:, None]) for v in out]
        return out, valid

    def samples(self, slots: np.ndarray) -> np.ndarray:
        return np.minimum(self._count[slots], self.length)


class _SlopeBasis:
    """What a least-squares slope over the valid samples needs of the mask alone, shared by
    every curve with that mask (the arithmetic of :func:`masked_slope`, done once)."""

    def __init__(self, valid: np.ndarray, dt: float) -> None:
        full = valid.all()
        self.w = None if full else valid.astype(float)  # None: all ones
        # the same rows give the same figures: compute each distinct mask once (all valid:
        # once per window length and step)
        if full:
            inverse = np.zeros(len(valid), dtype=np.int64)
            n, den, dt_, _ = _full_mask_figures(valid.shape[1], dt)
        else:
            code = np.packbits(valid, axis=1)
            _, first, inverse = np.unique(
                code.view(np.dtype((np.void, code.shape[1]))).ravel(),
                return_index=True,
                return_inverse=True,
            )
            n, den, _, w_dt = _mask_figures(valid[first], dt)
            inverse = inverse.ravel()
        self.n, self.den = n[inverse], den[inverse]
        self.w_dt = dt_[inverse] if full else w_dt[inverse]
        #: every row has two samples or more (its slope is defined)
        self.all_defined = bool(full and valid.shape[1] >= 2)

    def slope(self, y: np.ndarray) -> np.ndarray:
        """Slope of each row of ``y`` [units per s]."""
        wy = y if self.w is None else self.w * y  # 1.0 * y is y, bit for bit
        with np.errstate(invalid="ignore", divide="ignore"):
            y_mean = wy.sum(axis=1) / self.n
            num = (self.w_dt * (y - y_mean[:, None])).sum(axis=1)
            slope = num / self.den
        if self.all_defined and np.isfinite(slope).all():
            return slope  # what the general form gives then
        return np.where(self.n >= 2, np.nan_to_num(slope), 0.0)


def _mask_figures(
    masks: np.ndarray, dt: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Per mask row: valid samples, the slope's denominator, the times' offsets from their
    mean [s] and those offsets where valid (0 elsewhere)."""
    t = np.arange(masks.shape[1]) * dt
    w = masks.astype(float)
    n = w.sum(axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):
        t_mean = (w * t).sum(axis=1) / n
    dt_ = t[None, :] - t_mean[:, None]
    w_dt = w * dt_
    den = (w * dt_**2).sum(axis=1)
    return n, den, dt_, w_dt


@functools.cache
def _full_mask_figures(
    length: int, dt: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """:func:`_mask_figures` of one mask with every sample valid (read-only, shared)."""
    figures = _mask_figures(np.ones((1, length), dtype=bool), dt)
    for a in figures:
        a.flags.writeable = False
    return figures


def masked_slope(y: np.ndarray, valid: np.ndarray, dt: float) -> np.ndarray:
    """Least-squares slope of each row of ``y`` over its valid samples [units per s]."""
    return _SlopeBasis(valid, dt).slope(y)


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
    from scipy.signal import savgol_filter

    return savgol_filter(np.eye(length), samples, polyorder=2, axis=0, mode="interp")


def sign_flips(rate: np.ndarray, noise: float) -> np.ndarray:
    """Per row, how often the sign of ``rate`` flips, ignoring entries with |rate| <= noise."""
    rows, cols = np.nonzero((np.abs(rate) > noise) & (rate != 0))  # row-major order
    if len(rows) < 2:
        return np.zeros(len(rate))
    sign = rate[rows, cols] > 0
    flip = (rows[1:] == rows[:-1]) & (sign[1:] != sign[:-1])
    return np.bincount(rows[1:][flip], minlength=len(rate)).astype(float)


#: Up to this many rows a row maximum is one reduction; beyond, column by column is faster.
_FEW_ROWS = 16


def _row_max(a: np.ndarray) -> np.ndarray:
    """``a.max(axis=1)`` for short rows, column by column (the same values, faster)."""
    out = a[:, 0].copy()
    for j in range(1, a.shape[1]):
        np.maximum(out, a[:, j], out=out)
    return out


def cmetric_indicators(
    degree: np.ndarray,
    closeness: np.ndarray,
    speed_ratio: np.ndarray,
    valid: np.ndarray,
    dt: float,
    smoothing_samples: int,
    closeness_noise_per_s: float,
    overspeed_threshold: float,
) -> dict[str, np.ndarray]:
    """CMetric's indicators over rolling windows (rows = vehicles, columns = samples, one
    validity mask for all three curves).

    - ``overtaking``: slope of degree-with-memory, i.e. new slower neighbours per second;
    - ``overspeeding``: how far the fastest sample's speed / limit exceeds the threshold
      (samples where the limit is unknown, e.g. inside junctions, are NaN and skipped);
    - ``closeness_trend``: positive slope of closeness [1/s];
    - ``lane_change``: the largest |d closeness / dt| [1/s];
    - ``weaving``: sign changes of d closeness / dt above the noise, times its mean size [1/s].
    """
    basis = _SlopeBasis(valid, dt)
    overtaking = np.maximum(basis.slope(degree), 0.0)
    c = smooth(closeness, smoothing_samples)
    trend = np.maximum(basis.slope(c), 0.0)
    rate = np.diff(c, axis=1) / dt
    rate_valid = valid[:, 1:] & valid[:, :-1]
    if basis.w is not None:
        rate = np.where(rate_valid, rate, 0.0)
    size = np.abs(rate)
    if not rate.shape[1]:
        lane_change = np.zeros(len(c))
    elif len(size) <= _FEW_ROWS:  # the same maximum: no NaN, no -0.0 in |rate|
        lane_change = size.max(axis=1)
    else:
        lane_change = _row_max(size)
    n_rate = rate_valid.sum(axis=1)
    mean_size = np.where(n_rate > 0, size.sum(axis=1) / np.maximum(n_rate, 1), 0.0)
    weaving = sign_flips(rate, closeness_noise_per_s) * mean_size
    known = ~np.isnan(speed_ratio) if basis.w is None else valid & ~np.isnan(speed_ratio)
    ratio = np.where(known, speed_ratio, -np.inf)
    top = _row_max(ratio) if ratio.shape[1] else np.full(len(ratio), -np.inf)
    overspeeding = np.maximum(np.where(np.isfinite(top), top, 0.0) - overspeed_threshold, 0.0)
    return {
        "overtaking": overtaking,
        "overspeeding": overspeeding,
        "closeness_trend": trend,
        "lane_change": lane_change,
        "weaving": weaving,
    }
