"""The decision service: the junction controller as an HTTP/JSON microservice.

One more adapter over the pure core: it builds the same controller a simulation builds
(``gameplan_sumo.control``) and feeds it observations instead of SUMO snapshots. ``app``
is the API, ``state`` and ``registry`` its bounded in-memory state, ``client`` the run
loop's controller that asks a service, ``wire`` the JSON shapes both share.
"""
