"""From a registration to the controller a simulation would build: the junction models
(read from a ``.net.xml`` by an injected reader, or given explicitly), the strategy's
context with its seeded ``control`` stream, and the registered strategy's controller."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

from ..behavior import BehaviorConfig, ProfileContext, available_profiles, context_for
from ..control import ControlConfig, StrategyContext, available_strategies, strategy_factory
from ..control.events import TurnOrderControl
from ..control.oracle import ReadsHiddenValuations
from ..model.errors import ScenarioError
from ..model.network import Feeder, JunctionModel, Link, NetworkModel, Upstream
from ..model.seeds import SeedPlan
from .errors import ServiceError
from .schema import JunctionSpec, Registration
from .settings import ServiceSettings
from .state import Area

#: Reads junction models from a ``.net.xml`` (``gameplan_sumo.sumo.netread.load_network_model``,
#: injected by the ``serve`` command: the service layer does not import the SUMO adapter).
NetworkReader = Callable[[Path, list[str]], NetworkModel]


def explicit_junction(spec: JunctionSpec, field: str) -> JunctionModel:
    """A junction model from its explicit description; inconsistencies name their field."""
    lanes = [lane.id for lane in spec.incoming_lanes]
    for k, lane in enumerate(lanes):
        if lanes.index(lane) != k:
            raise ServiceError(422, f"{field}.incoming_lanes.{k}.id", f"lane {lane!r} twice")
    links, seen = [], set()
    for k, link in enumerate(spec.links):
        if link.index in seen:
            raise ServiceError(422, f"{field}.links.{k}.index", f"link index {link.index} twice")
        if link.from_lane not in lanes:
            raise ServiceError(
                422, f"{field}.links.{k}.from_lane", f"{link.from_lane!r} is no incoming lane"
            )
        seen.add(link.index)
        links.append(Link(**link.model_dump()))
    foes = set()
    for k, (a, b) in enumerate(spec.conflicts):
        if a not in seen or b not in seen or a == b:
            raise ServiceError(
                422, f"{field}.conflicts.{k}", f"({a}, {b}) is not a pair of distinct link indices"
            )
        foes |= {(a, b), (b, a)}
    flowing = {lane.id for lane in spec.incoming_lanes if lane.flowing}
    major = {lane.id for lane in spec.incoming_lanes if lane.major}
    feeders = tuple(Feeder(**f.model_dump()) for f in spec.feeders)
    # a feeder flows (is major) as the short lane it feeds does, as the network reader has it
    flowing |= {f.lane for f in feeders if f.feeds in flowing}
    major |= {f.lane for f in feeders if f.feeds in major}
    return JunctionModel(
        id=spec.id,
        node_type=spec.node_type,
        incoming_lanes=tuple(lanes),
        incoming_lane_length_m=tuple(lane.length_m for lane in spec.incoming_lanes),
        outgoing_edges=tuple(spec.outgoing_edges),
        links=tuple(links),
        foes=frozenset(foes),
        flowing_lanes=frozenset(flowing),
        feeders=feeders,
        major_lanes=frozenset(major),
        upstream=tuple(Upstream(**u.model_dump()) for u in spec.upstream),
        path_offsets=tuple((p.lane, p.link, p.offset_m) for p in spec.path_lanes),
        path_length_m=tuple((int(k), length) for k, length in spec.path_length_m),
        crossing_m=tuple((c.a, c.b, c.at_m) for c in spec.crossings),
        crossing_clear_m=tuple(
            (c.a, c.b, c.clear_m) for c in spec.crossings if c.clear_m is not None
        ),
        path_speed_m_s=tuple((int(k), v) for k, v in spec.path_speed_m_s),
        internal_stop_m=tuple((int(k), at) for k, at in spec.internal_stops),
    )


def _allowed(path: Path, net_dirs: tuple[str, ...]) -> bool:
    roots = [Path(d).resolve() for d in net_dirs] or [Path.cwd().resolve()]
    return any(path == root or root in path.parents for root in roots)


def network_of(
    reg: Registration, reader: NetworkReader | None, net_dirs: tuple[str, ...]
) -> tuple[NetworkModel, ProfileContext]:
    """The area's network model and its profiles' map data."""
    if (reg.net_file is None) == (reg.junctions is None):
        raise ServiceError(422, "net_file", "give either net_file (with junction_ids) or junctions")
    if reg.junctions is not None:
        if reg.junction_ids is not None or reg.speed_limit_m_s is not None:
            raise ServiceError(
                422, "junction_ids", "junction_ids and speed_limit_m_s go with net_file only"
            )
        models = [explicit_junction(s, f"junctions.{k}") for k, s in enumerate(reg.junctions)]
        ids = [m.id for m in models]
        for k, jid in enumerate(ids):
            if ids.index(jid) != k:
                raise ServiceError(422, f"junctions.{k}.id", f"junction {jid!r} twice")
        lanes = dict(reg.lane_speed_m_s)
        net = NetworkModel(
            path=Path("<explicit>"),
            junctions={m.id: m for m in models},
            source_edges=(),
            sink_edges=(),
            successors={},
            edge_length_m={},
            normal_edges=(),
            lane_speed_m_s=lanes,
        )
        return net, ProfileContext(reg.step_length_s, lanes)
    if reg.junction_ids is None:
        raise ServiceError(422, "junction_ids", "a net_file registration needs junction_ids")
    if reg.lane_speed_m_s:
        raise ServiceError(422, "lane_speed_m_s", "comes from the net_file; leave it out")
    if reader is None:
        raise ServiceError(422, "net_file", "this service was started without a network reader")
    if "\x00" in reg.net_file:
        raise ServiceError(422, "net_file", "not a path (it has a NUL character)")
    path = Path(reg.net_file).resolve()
    if not _allowed(path, net_dirs):
        raise ServiceError(403, "net_file", f"{reg.net_file} is outside the allowed net_dirs")
    if not path.is_file():
        raise ServiceError(422, "net_file", f"{reg.net_file} is not a file")
    try:
        net = reader(path, list(reg.junction_ids))
    except ScenarioError as exc:
        raise ServiceError(422, "net_file", str(exc)) from None
    return net, context_for(net, reg.step_length_s, reg.speed_limit_m_s)


def build_controller(
    reg: Registration, network: NetworkModel, profile_context: ProfileContext
) -> TurnOrderControl:
    """The registered strategy's controller, exactly as a simulation of that seed builds it."""
    if reg.strategy not in available_strategies():
        raise ServiceError(
            422, "strategy", f"unknown {reg.strategy!r} (available: {available_strategies()})"
        )
    if reg.behavior.profile not in available_profiles():
        raise ServiceError(
            422, "behavior.profile", f"unknown {reg.behavior.profile!r} ({available_profiles()})"
        )
    b = reg.behavior
    if b.window_s < 2 * reg.step_length_s:
        raise ServiceError(422, "behavior.window_s", "must cover at least two steps")
    if reg.control.wallet_min > reg.control.wallet_max:
        raise ServiceError(422, "control.wallet_min", "must be <= control.wallet_max")
    context = StrategyContext(
        network=network,
        control=ControlConfig(**reg.control.model_dump()),
        concurrent=reg.concurrent,
        behavior=BehaviorConfig(**b.model_dump()),
        profile_context=profile_context,
        rng=SeedPlan(reg.seed).rng("control"),
    )
    try:
        controller = strategy_factory(reg.strategy)(context)
    except (KeyError, ValueError, TypeError) as exc:  # e.g. an unknown setting value
        raise ServiceError(422, "behavior", f"cannot build {reg.strategy!r}: {exc}") from None
    if not isinstance(controller, TurnOrderControl):
        raise ServiceError(422, "strategy", f"{reg.strategy!r} orders no turns (no controller)")
    if isinstance(controller, ReadsHiddenValuations):
        raise ServiceError(
            422,
            "strategy",
            f"{reg.strategy!r} reads the simulated drivers' hidden valuations: an ablation "
            "for simulations only, it cannot run behind the decision service",
        )
    return controller


def build_area(
    reg: Registration, area_id: str, settings: ServiceSettings, reader: NetworkReader | None
) -> Area:
    """The area ``reg`` describes, within the service's cost limits."""
    network, profile_context = network_of(reg, reader, settings.net_dirs)
    if reg.behavior.radius_m > settings.max_radius_m:
        raise ServiceError(
            422,
            "behavior.radius_m",
            f"{reg.behavior.radius_m} m is above this service's max_radius_m "
            f"({settings.max_radius_m} m)",
            "limit-exceeded",
        )
    controller = build_controller(reg, network, profile_context)
    return Area(
        area_id, reg.strategy, controller, network.junctions, settings, reg.behavior.radius_m
    )
