"""The position (sponsored-search) auction that turns bids into a turn order (pure, no SUMO).

n active agents bid for n turns. Turn j has slot quality alpha_j = 1 / j (the time reward
1/t_j with t_j proportional to the turn), strictly decreasing. The highest bid moves
first; ties are broken at random by the run's seeded generator. Payments are the
Myerson/VCG payments of the position auction (Roughgarden, *Twenty Lectures on
Algorithmic Game Theory*, lecture 3): with bids sorted b_1 >= ... >= b_n and
alpha_{n+1} = 0, the agent on turn i pays p_i = sum_{j=i}^{n} b_{j+1} (alpha_j - alpha_{j+1}).
Utility u_i = v_i alpha_i - p_i and welfare sum v_i alpha_i need the true valuations v,
which only the evaluation side knows (:func:`utilities`, :func:`welfare`).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from ..behavior import rank_descending


def slot_qualities(n: int) -> np.ndarray:
    """alpha_j = 1 / j for turns j = 1..n."""
    return 1.0 / np.arange(1, n + 1)


def position_payments(sorted_bids: Sequence[float], alpha: Sequence[float]) -> np.ndarray:
    """Payment of the agent in each slot, for bids sorted high to low (one per agent; there
    may be more bids than slots) and slot qualities ``alpha`` (decreasing)."""
    b = np.asarray(sorted_bids, dtype=float)
    a = np.append(np.asarray(alpha, dtype=float), 0.0)
    k = len(a) - 1
    nxt = np.append(b[1:], 0.0)  # b_{j+1}, zero past the last bidder
    terms = np.zeros(k)
    m = min(k, len(b))
    terms[:m] = nxt[:m] * (a[:m] - a[1 : m + 1])
    # p_i = sum_{j >= i} terms_j  (reverse cumulative sum)
    return np.cumsum(terms[::-1])[::-1][:m]


@dataclass(frozen=True)
class AuctionResult:
    """One auction: who bid what, the turn order, and each turn's quality and payment."""

    #: Turn order: ``order[0]`` moves first.
    order: tuple[str, ...]
    #: Bids aligned with ``order``.
    bids: np.ndarray
    #: alpha per turn, aligned with ``order``.
    slot_quality: np.ndarray
    #: Position-auction payments aligned with ``order``.
    payments: np.ndarray

    def turn_of(self, agent: str) -> int:
        """0-based turn of ``agent``."""
        return self.order.index(agent)


def run_auction(bids: Mapping[str, float], rng: np.random.Generator) -> AuctionResult:
    """Allocate turns by descending bid (random, seeded tie-breaks) and compute payments."""
    agents = list(bids)
    values = np.array([bids[a] for a in agents], dtype=float)
    if 0 < len(agents) <= _SMALL and not np.isnan(values).any():
        return _small_auction(agents, values.tolist(), rng)
    rank = rank_descending(values, rng) if len(agents) else np.zeros(0, dtype=int)
    order = tuple(agents[i] for i in rank)
    sorted_bids = values[rank]
    alpha = slot_qualities(len(order))
    return AuctionResult(order, sorted_bids, alpha, position_payments(sorted_bids, alpha))


#: Auctions up to this many agents (nearly all of them) are run in plain Python.
_SMALL = 8


def _small_auction(
    agents: list[str], values: list[float], rng: np.random.Generator
) -> AuctionResult:
    """:func:`run_auction` without numpy's per-call overhead: the same tie-break draws and
    the same floating-point operations in the same order, so the same result to the bit."""
    ties = rng.random(len(values)).tolist()
    rank = sorted(range(len(values)), key=lambda k: (-values[k], ties[k]))
    b = [values[k] for k in rank]
    n = len(b)
    alpha = [1.0 / j for j in range(1, n + 1)] + [0.0]
    payments = [0.0] * n
    total = 0.0
    for j in range(n - 1, -1, -1):  # p_i = sum_{j >= i} b_{j+1} (alpha_j - alpha_{j+1})
        total += (b[j + 1] if j + 1 < n else 0.0) * (alpha[j] - alpha[j + 1])
        payments[j] = total
    return AuctionResult(
        tuple(agents[k] for k in rank), np.array(b), np.array(alpha[:n]), np.array(payments)
    )


def utilities(result: AuctionResult, valuations: Mapping[str, float]) -> np.ndarray:
    """u_i = v_i alpha_i - p_i per turn (evaluation only: needs the hidden valuations)."""
    v = np.array([valuations[a] for a in result.order], dtype=float)
    return v * result.slot_quality - result.payments


def welfare(result: AuctionResult, valuations: Mapping[str, float]) -> float:
    """sum_i v_i alpha_i (evaluation only)."""
    v = np.array([valuations[a] for a in result.order], dtype=float)
    return float(v @ result.slot_quality)
