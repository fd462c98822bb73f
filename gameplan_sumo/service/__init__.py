"""The decision service: the junction controller as an HTTP/JSON microservice.

One more adapter over the pure core: it builds the same controller a simulation builds
(``gameplan_sumo.control``) and feeds it observations instead of SUMO snapshots. ``app`` is
the API (``guard`` its front door, ``errors`` its problem documents, ``openapi`` its
document), ``registry`` the areas with their owners and leases, ``state`` an area's bounded
in-memory state, ``decisions`` and ``workers`` where decisions run, ``server`` and
``transport`` how it is served; ``schema`` the request and answer bodies (``sections`` the
scenario's settings sections, with the scenario checks' ranges and choices); ``client`` and
``remote`` the run loop's side, ``wire`` the JSON shapes both share. The contract:
docs/service.md.
"""
