"""Settings of the junction controller (the scenario's ``control:`` section)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal


@dataclass(frozen=True)
class ControlConfig:
    """Junction controller (auction strategies), see ``gameplan_sumo/control/turns.py``."""

    #: At priority junctions: ``flow``: the major road flows (never held; slowed only for a
    #: vehicle released onto the junction) and the minor roads go by the turn order through
    #: gaps in it; ``auction``: every approach is held and ordered by the auction.
    priority: Literal["flow", "auction"] = "flow"
    #: ``advisory``: held vehicles on their way to the stop line are slowed early so that
    #: they get there about when their turn can come, not to stop there (control/pacing.py);
    #: ``off``: they drive up to their hold and wait there.
    pacing: Literal["off", "advisory"] = "off"
    #: Pacing looks this far before the stop line for lane leads [m] (beyond the control
    #: zone they come after the whole turn order).
    pacing_lookahead_m: float = 150.0
    #: A paced vehicle's slot keeps this margin after a conflicting vehicle has cleared [s].
    pacing_margin_s: float = 1.0
    #: Pacing slows a vehicle by at most this much per second [m/s^2] (comfort).
    pacing_decel_m_s2: float = 1.5
    #: Pacing never advises a speed below this [m/s]: there the vehicle is held as without.
    pacing_min_speed_m_s: float = 3.0
    #: Lead vehicles this close to the stop line are active agents [m]: the one control
    #: zone of the controller, the deadlock detector and profile evaluation.
    zone_length_m: float = 50.0
    #: Hold vehicles this far before the end of their incoming lane [m].
    stop_before_end_m: float = 1.0
    #: Release the first waiting agent when nothing moved at a junction for this long [s].
    watchdog_s: float = 20.0
    #: A vehicle still in the box lets a crossing movement go when, at its speed, it will
    #: have cleared the crossing this long before the other vehicle can reach it [s].
    clearance_margin_s: float = 1.0
    #: Flowing traffic (ring, main road) that must yield slows to this share of its speed...
    yield_speed_factor: float = 0.5
    #: ...but not below this [m/s].
    min_yield_speed_m_s: float = 5.0
    #: Merging into flowing traffic only when no conflicting vehicle is this close in time [s].
    merge_gap_s: float = 3.0
    #: Don't block the box: no release while a vehicle slower than ``exit_slow_m_s`` is within
    #: this distance of the start of the movement's exit lane [m, m/s].
    exit_room_m: float = 12.5
    exit_slow_m_s: float = 3.0
    #: Gridlock: a cycle of lanes, each lead queueing into the next, each with a vehicle slower
    #: than ``exit_slow_m_s`` within ``gridlock_room_m`` of its start, is a gridlock forming;
    #: it is dissolved (no entries into its lanes, exits from it first) until
    #: ``gridlock_clear_s`` after it was last seen [m, s]; gridlock_clear_s 0: never.
    gridlock_room_m: float = 25.0
    gridlock_clear_s: float = 20.0
    #: Short cycles of lanes (a block's sides, a small ring) keep room for this many vehicles:
    #: no entry from outside that would leave less [vehicles]; 0: no reserve.
    cycle_reserve_veh: int = 1
    #: Economic auction: initial wallets drawn uniformly in [wallet_min, wallet_max] [credits].
    wallet_min: float = 50.0
    wallet_max: float = 150.0
    #: Economic auction: share of its wallet a driver bids.
    bid_share: float = 0.1
    #: Economic auction: system-wallet credits added per second a lead has waited.
    subsidy_per_s: float = 0.5
