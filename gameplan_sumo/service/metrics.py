"""Prometheus metrics of one service process (``GET /metrics``, text format 0.0.4)."""

from __future__ import annotations

from collections.abc import Callable

from prometheus_client import CollectorRegistry, Counter, Gauge, Histogram, generate_latest

#: Latency buckets [s]: the decision budget is a few milliseconds.
LATENCY_BUCKETS_S = (0.0005, 0.001, 0.002, 0.005, 0.01, 0.02, 0.05, 0.1, 0.25, 1.0)


class ServiceMetrics:
    """Requests, their latency, auctions (labelled by the junctions of live areas only),
    errors, registered junctions, tracked vehicles, failed areas."""

    def __init__(
        self,
        tracked: Callable[[], int],
        junctions: Callable[[], int],
        failed: Callable[[], int] = lambda: 0,
    ) -> None:
        self.registry = CollectorRegistry()
        r = self.registry
        self.requests = Counter(
            "gameplan_requests", "HTTP requests answered", ["route", "status"], registry=r
        )
        self.latency = Histogram(
            "gameplan_request_latency_seconds",
            "Time to answer a request [s]",
            ["route"],
            buckets=LATENCY_BUCKETS_S,
            registry=r,
        )
        self.errors = Counter(
            "gameplan_errors", "Requests answered with a 4xx or 5xx status", ["route"], registry=r
        )
        self.auctions = Counter(
            "gameplan_auctions", "Auctions held", ["area", "junction"], registry=r
        )
        self.observations = Counter(
            "gameplan_observed_vehicles", "Vehicle states received", registry=r
        )
        Gauge(
            "gameplan_vehicles_tracked", "Vehicles tracked over all areas", registry=r
        ).set_function(tracked)
        Gauge("gameplan_junctions", "Junctions registered", registry=r).set_function(junctions)
        Gauge(
            "gameplan_areas_failed", "Areas whose controller failed (until reset)", registry=r
        ).set_function(failed)

    def forget_area(self, area_id: str, junction_ids: list[str]) -> None:
        """Drop the labels of an area's junctions when it goes (bounded label sets)."""
        for jid in junction_ids:
            self.auctions.remove(area_id, jid)

    def record(self, route: str, status: int, seconds: float) -> None:
        self.requests.labels(route, str(status)).inc()
        self.latency.labels(route).observe(seconds)
        if status >= 400:
            self.errors.labels(route).inc()

    def text(self) -> bytes:
        return generate_latest(self.registry)
