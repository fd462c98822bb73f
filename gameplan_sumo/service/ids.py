"""Ids in the service's bodies and paths. An area id is also a path segment
(``/v1/areas/{area_id}``), so it may not hold a ``/`` nor be ``.`` or ``..``: the
front door refuses a path whose area segment breaks that rule (an encoded ``%2F`` would
otherwise route to another resource) before any route is chosen."""

from __future__ import annotations

import re
from typing import Annotated
from urllib.parse import unquote_to_bytes

from pydantic import AfterValidator, StringConstraints, WithJsonSchema
from pydantic_core import PydanticCustomError

from .errors import ServiceError

#: An id as SUMO writes them: 1-128 printable characters.
Id = Annotated[str, StringConstraints(min_length=1, max_length=128, pattern=r"^[^\x00-\x1f]+$")]
#: A SUMO lane id ``<edge>_<index>`` (holds are placed on the edge's lane of that index).
LaneId = Annotated[
    str, StringConstraints(min_length=3, max_length=128, pattern=r"^[^\x00-\x1f]+_[0-9]{1,4}$")
]
OptionalId = Annotated[str, StringConstraints(max_length=128, pattern=r"^[^\x00-\x1f]*$")]

#: An area id: an ``Id`` without ``/`` that is not ``.`` or ``..`` (no look-ahead: JSON
#: Schema's and pydantic's regex dialects both read this one).
AREA_ID_PATTERN = (
    r"^(?:[^\x00-\x1f/.][^\x00-\x1f/]*"  # not starting with a dot,
    r"|\.[^\x00-\x1f/.][^\x00-\x1f/]*"  # one dot and more,
    r"|\.\.[^\x00-\x1f/]+)$"  # two dots and more
)
AREA_ID_MAX = 128
AREA_ID_RULE = "1-128 printable characters, no '/', not '.' or '..'"
_AREA_ID = re.compile(AREA_ID_PATTERN)
#: A UTF-16 surrogate code point: in a string decoded from JSON, one that was not paired
#: (an escaped pair decodes to one character); no Unicode text, and not encodable as UTF-8.
SURROGATE = re.compile("[\ud800-\udfff]")
#: Paths whose next segment is an area id.
AREAS_PREFIX = b"/v1/areas/"


def area_id_fault(area_id: str) -> str | None:
    """Why ``area_id`` cannot name an area, or None if it can."""
    if not area_id:
        return f"empty ({AREA_ID_RULE})"
    if SURROGATE.search(area_id):  # from a JSON escape; it could not be sent back as UTF-8
        return "holds an unpaired UTF-16 surrogate (not Unicode text)"
    if len(area_id) > AREA_ID_MAX or not _AREA_ID.match(area_id):
        shown = (
            repr(area_id)
            if len(area_id) <= 60
            else f"{area_id[:60]!r}... ({len(area_id)} characters)"
        )
        return f"{shown} is no area id ({AREA_ID_RULE})"
    return None


def _checked(area_id: str) -> str:
    why = area_id_fault(area_id)
    if why is not None:
        raise PydanticCustomError("area_id", why)
    return area_id


#: An area id in a body: the rule above, said in words when broken (not as the pattern).
AreaId = Annotated[
    str,
    AfterValidator(_checked),
    WithJsonSchema(
        {"type": "string", "minLength": 1, "maxLength": AREA_ID_MAX, "pattern": AREA_ID_PATTERN}
    ),
]


def path_fault(raw_path: bytes) -> ServiceError | None:
    """422 naming ``area_id`` if the area segment of a request's path as sent (percent
    escapes not yet decoded) is no area id; None otherwise (also for other paths)."""
    if not raw_path.startswith(AREAS_PREFIX):
        return None
    segment = raw_path[len(AREAS_PREFIX) :].split(b"/", 1)[0]
    if not segment:
        return ServiceError(422, "area_id", "empty (the areas are listed at /v1/areas, no '/')")
    why = area_id_fault(unquote_to_bytes(segment).decode("utf-8", "replace"))
    return None if why is None else ServiceError(422, "area_id", why)
