"""The service's one error: an HTTP status, the field (or resource) at fault, and why."""

from __future__ import annotations


class ServiceError(Exception):
    """Bad input or a conflict; raised before any state changes."""

    def __init__(self, status: int, field: str, message: str) -> None:
        super().__init__(f"{field}: {message}")
        self.status = status
        self.field = field
        self.message = message

    def body(self) -> dict[str, str]:
        return {"field": self.field, "error": f"{self.field}: {self.message}"}
