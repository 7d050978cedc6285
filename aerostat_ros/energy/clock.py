"""Sim time as UTC: the start time (an ISO 8601 instant, parameter ``start_time_utc``) plus the sim's seconds."""

from __future__ import annotations

from datetime import datetime, timezone


def start_time_unix_s(text: str) -> float:
    """The Unix time (s, UTC) of an ISO 8601 instant with its zone ('2026-03-20T00:00:00Z', '...+08:00');
    ValueError saying why for anything else (no zone: a local time of no one knows where)."""
    if not isinstance(text, str) or not text.strip():
        raise ValueError(f"an ISO 8601 instant such as 2026-03-20T00:00:00Z is needed, got {text!r}")
    try:
        instant = datetime.fromisoformat(text.strip())
    except ValueError:
        raise ValueError(f"{text!r} is not an ISO 8601 instant (such as 2026-03-20T00:00:00Z)") from None
    if instant.tzinfo is None:
        raise ValueError(f"{text!r} has no time zone: end it with Z for UTC or give its offset (+08:00)")
    return instant.timestamp()


def iso_utc(unix_s: float) -> str:
    """A Unix time as ISO 8601 UTC, to the second."""
    return datetime.fromtimestamp(unix_s, timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ")
