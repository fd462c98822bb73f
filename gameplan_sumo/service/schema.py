"""Request and answer bodies of the decision service (pydantic v2, strict: unknown fields,
non-finite numbers and out-of-range values are rejected with the field's name). Units:
positions [m] in the network's coordinates, speeds [m/s], headings [deg, SUMO's angle: 0 =
north, clockwise], times [s] on the client's clock."""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import BaseModel, BeforeValidator, ConfigDict, Field, StringConstraints

from .descriptions import describe
from .ids import AreaId, Id, LaneId, OptionalId
from .sections import STRICT, BehaviorSettings, ControlSettings, Int, whole
from .settings import MAX_BATCH_CAP, MAX_JUNCTIONS_CAP

#: The largest scenario seed (SUMO's seed is a 32-bit int), as the scenario checks have it
#: (``config.checks.MAX_SEED``; a test keeps the two equal). Above it the served document's
#: bound would be a float that rounds past it (2**63 - 1 was sent as 9223372036854776000).
MAX_SEED = 2**31 - 1

DOCUMENTED = ConfigDict(use_attribute_docstrings=True)


class LaneSpec(BaseModel):
    model_config = STRICT
    id: LaneId
    length_m: float = Field(gt=0, le=100_000)
    flowing: bool = False
    """Traffic that yields by slowing, never stopped (a roundabout's ring, a main road)."""
    major: bool = False
    """The major road of a priority junction (flows under ``control.priority: flow``)."""


class FeederSpec(BaseModel):
    """A lane before an incoming lane too short to stop on: holds go at its end."""

    model_config = STRICT
    lane: LaneId
    feeds: LaneId
    """The short incoming lane it leads onto."""
    length_m: float = Field(gt=0, le=100_000)
    beyond_m: float = Field(ge=0, le=100_000)
    """Distance from its end to the junction's stop line [m]."""
    via_node: OptionalId = ""
    """The node between it and the short lane."""


class UpstreamSpec(BaseModel):
    """A lane before a flowing or major lane, watched for traffic on its way there."""

    model_config = STRICT
    lane: Id
    toward: LaneId
    """The incoming lane it leads to."""
    next_edge: Id
    """The edge a vehicle on it takes next on its way there."""
    length_m: float = Field(ge=0, le=100_000)
    """Its length [m] (0 for an internal lane)."""
    beyond_m: float = Field(ge=0, le=100_000)
    """Distance from its end to the stop line [m]."""


class PathLaneSpec(BaseModel):
    """An internal lane of a movement's path through the box."""

    model_config = STRICT
    lane: Id
    link: Int = Field(ge=0, le=100_000)
    offset_m: float = Field(ge=0, le=100_000)
    """Distance of its start from the start of the path [m]."""


LinkPairs = list[Annotated[list[float], Field(min_length=2, max_length=2)]]


class CrossingSpec(BaseModel):
    """Two crossing movements: a vehicle on ``a`` blocks ``b`` from ``at_m`` to ``clear_m``."""

    model_config = STRICT
    a: Int = Field(ge=0, le=100_000)
    b: Int = Field(ge=0, le=100_000)
    at_m: float = Field(ge=0, le=100_000)
    clear_m: float | None = Field(None, ge=0, le=100_000)


class LinkSpec(BaseModel):
    """One movement (SUMO link) from an incoming lane onto an outgoing edge."""

    model_config = STRICT
    index: Int = Field(ge=0, le=100_000)
    from_lane: LaneId
    to_edge: Id
    to_lane: OptionalId = ""
    via_lane: OptionalId = ""
    """First internal lane (``:<junction>_<link>_<lane>``); '' if the model has none."""
    direction: Annotated[str, StringConstraints(max_length=4)] = "s"
    state: Annotated[str, StringConstraints(max_length=4)] = "m"


class JunctionSpec(BaseModel):
    """A junction as the controller models it: approaches, movements, conflicting pairs."""

    model_config = STRICT
    id: Id
    node_type: Annotated[str, StringConstraints(max_length=64)] = "unknown"
    incoming_lanes: list[LaneSpec] = Field(min_length=1, max_length=256)
    outgoing_edges: list[Id] = Field(default=[], max_length=256)
    links: list[LinkSpec] = Field(default=[], max_length=4096)
    conflicts: list[Annotated[list[Int], Field(min_length=2, max_length=2)]] = Field(
        default=[], max_length=100_000
    )
    """Link index pairs that cross or merge (either order; stored both ways)."""
    feeders: list[FeederSpec] = Field(default=[], max_length=1024)
    upstream: list[UpstreamSpec] = Field(default=[], max_length=10_000)
    path_lanes: list[PathLaneSpec] = Field(default=[], max_length=20_000)
    """The internal lanes of each movement's path, and each path's length [m] by link index."""
    path_length_m: LinkPairs = Field(default=[], max_length=4096)
    crossings: list[CrossingSpec] = Field(default=[], max_length=100_000)
    path_speed_m_s: LinkPairs = Field(default=[], max_length=4096)
    internal_stops: LinkPairs = Field(default=[], max_length=4096)


class Registration(BaseModel):
    """Junctions to control together as one *area*: one controller, one clock, one random
    stream, one behaviour profile over all the area's vehicles. Give either ``net_file`` and
    ``junction_ids`` or an explicit ``junctions`` model (with ``lane_speed_m_s``)."""

    model_config = STRICT
    area: AreaId | None = None
    """Area id (no '/', not '.' or '..'; refused with 409 if taken; left out: the server issues one)."""
    strategy: Id = "gameplan"
    seed: Int = Field(1, ge=0, le=MAX_SEED)
    """The scenario seed (its range: ``config.checks.MAX_SEED``): the controller draws from its ``control`` stream."""
    step_length_s: float = Field(0.5, ge=0.05, le=10)
    """Interval between observations [s] (the profiles' time step)."""
    concurrent: bool = True
    control: ControlSettings = ControlSettings()  # type: ignore[valid-type]
    behavior: BehaviorSettings = BehaviorSettings()  # type: ignore[valid-type]
    net_file: Annotated[str, StringConstraints(min_length=1, max_length=4096)] | None = None
    junction_ids: list[Id] | None = Field(None, min_length=1, max_length=MAX_JUNCTIONS_CAP)
    speed_limit_m_s: float | None = Field(None, gt=0, le=200)
    """Speed limit on every lane instead of the map's [m/s] (``net_file`` only)."""
    junctions: list[JunctionSpec] | None = Field(None, min_length=1, max_length=MAX_JUNCTIONS_CAP)
    lane_speed_m_s: dict[Id, Annotated[float, Field(gt=0, le=200)]] = Field(
        default={}, max_length=200_000
    )
    """Speed limit per lane [m/s]: map data for the profiles (explicit model)."""


class VehicleObservation(BaseModel):
    model_config = STRICT
    id: Id
    x_m: float = Field(ge=-1e7, le=1e7)
    y_m: float = Field(ge=-1e7, le=1e7)
    speed_m_s: float = Field(ge=0, le=150)
    heading_deg: float = Field(ge=-360, le=360)
    lane: Id
    """The lane it is on: an incoming lane of a junction model, an internal lane ``:<junction>_…`` while crossing, or any other lane id."""
    lane_pos_m: float = Field(ge=0, le=100_000)
    """Distance from the lane's start [m]."""
    next_edge: OptionalId = ""
    """Intended movement: the next edge of its route ('' at its last edge or unknown)."""
    after_next_edge: OptionalId = ""
    """The edge of its route after ``next_edge`` ('' when unknown): its turn at a junction just beyond an approach too short to stop on."""
    length_m: float = Field(5.0, gt=0, le=100)
    """Its length [m] (SUMO's default car when not measured)."""


class ObservationBatch(BaseModel):
    """Vehicle states of one area at one instant. ``complete``: these are all its vehicles
    (any other is gone); otherwise unreported vehicles keep their last state until they
    expire (``vehicle_expiry_s``) or are listed in ``left``."""

    model_config = STRICT
    area: AreaId
    time_s: float = Field(ge=0, le=1e9)
    complete: bool = False
    left: list[Id] = Field(default=[], max_length=MAX_BATCH_CAP)
    vehicles: list[VehicleObservation] = Field(max_length=MAX_BATCH_CAP)


class DefectionReport(BaseModel):
    """A held vehicle went out of turn (seen by the client's sensors)."""

    model_config = STRICT
    area: AreaId
    junction: Id
    vehicle: Id
    link: Annotated[int, Field(ge=0, le=100_000), BeforeValidator(whole)] | None = None
    """Its movement (link index), if known."""
    time_s: float = Field(ge=0, le=1e9)


class CommandOut(BaseModel):
    """A vehicle command: ``hold`` (stop on ``edge``/``lane_index`` at ``pos_m``),
    ``release``, ``set_speed`` (negative: back to the vehicle's own), ``set_speed_mode``."""

    model_config = DOCUMENTED

    kind: Literal["hold", "release", "set_speed", "set_speed_mode"]
    vehicle: str
    edge: str | None = None
    lane_index: int | None = None
    pos_m: float | None = None
    speed_m_s: float | None = None
    mode: int | None = None


class AuctionOut(BaseModel):
    model_config = DOCUMENTED
    auction_id: int
    junction: str
    time_s: float
    strategy: str
    concurrent: bool
    order: list[str]
    bids: list[float]
    slot_quality: list[float]
    payments: list[float]
    released_before: list[str]


class ReleaseOut(BaseModel):
    model_config = DOCUMENTED
    auction_id: int
    junction: str
    vehicle: str
    time_s: float
    forced: bool


class EntryOut(BaseModel):
    model_config = DOCUMENTED
    junction: str
    vehicle: str
    how: Literal["released", "forced", "defected", "unheld"]
    go_s: float
    active_s: float


class JunctionDecision(BaseModel):
    model_config = DOCUMENTED
    auction_id: int
    turn_order: list[str]
    """Vehicles still waiting, first to go first."""
    held_agents: list[str]


class VehicleDecision(BaseModel):
    model_config = DOCUMENTED
    junction: str
    decision: Literal["hold", "go"]


class ObservationAnswer(BaseModel):
    model_config = DOCUMENTED
    area: str
    time_s: float
    status: Literal["applied", "repeated"]
    """``applied``, or ``repeated``: the same batch as the last one, answered as before."""
    junctions: dict[str, JunctionDecision]
    vehicles: dict[str, VehicleDecision]
    commands: list[CommandOut]
    auctions: list[AuctionOut]
    releases: list[ReleaseOut]
    entries: list[EntryOut]
    expired: list[str]
    """Vehicles forgotten at this step (not reported for ``vehicle_expiry_s``)."""
    tracked_vehicles: int
    decide_ms: float


class DefectionAnswer(BaseModel):
    model_config = DOCUMENTED
    junction: str
    state: JunctionDecision
    entries: list[EntryOut]


class RegistrationAnswer(BaseModel):
    model_config = DOCUMENTED
    area: str
    key: str
    """The area key: send it as ``X-Area-Key`` to post to, replace, reset or delete the area."""
    lease_s: float
    """The area is dropped after this long without traffic [s]."""
    strategy: str
    seed: int
    junctions: list[str]
    incoming_lanes: int


class AreaState(BaseModel):
    model_config = DOCUMENTED
    area: str
    strategy: str
    seed: int
    junctions: list[str]
    status: Literal["ok", "failed"]
    """``failed``: its controller raised; observations get 409 until its owner resets it."""
    failure: str | None
    last_time_s: float | None
    """Time of the last observation applied [s] (None: none yet)."""
    tracked_vehicles: int
    lease_left_s: float
    """Time until the area is dropped unless used [s]."""


class AreaList(BaseModel):
    model_config = DOCUMENTED
    areas: list[AreaState]


class Problem(BaseModel):
    """An RFC 9457 problem document (``application/problem+json``)."""

    model_config = DOCUMENTED

    type: str
    title: str
    status: int
    code: str
    """Stable error code (``invalid``, ``not-owner``, ``time-order``, ``busy``, …)."""
    field: str
    """The field (dotted path) or resource at fault, e.g. ``vehicles.3.speed_m_s``."""
    detail: str
    errors: list[str] = []
    """Every problem found, when there were several."""


describe(
    {
        name: model
        for name, model in list(globals().items())
        if isinstance(model, type) and issubclass(model, BaseModel) and model is not BaseModel
    }
)
