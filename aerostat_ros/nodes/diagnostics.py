"""A node's status on /diagnostics: one ``DiagnosticStatus`` from a level's name, a message and the values, with the
level map in one place (every node and the sim's sensors build theirs here)."""

from __future__ import annotations

from diagnostic_msgs.msg import DiagnosticStatus, KeyValue

# a level's name -> diagnostic_msgs' byte (REP-107's OK, WARN, ERROR, STALE)
LEVELS = {"ok": DiagnosticStatus.OK, "warn": DiagnosticStatus.WARN, "error": DiagnosticStatus.ERROR,
          "stale": DiagnosticStatus.STALE}


def diagnostic_status(name: str, hardware_id: str, level: str, message: str, values: dict | None = None
                      ) -> DiagnosticStatus:
    """A status: ``level`` by name (``LEVELS``), ``values`` as key -> text."""
    return DiagnosticStatus(name=name, hardware_id=hardware_id, level=LEVELS[level], message=message,
                            values=[KeyValue(key=k, value=v) for k, v in (values or {}).items()])


def add_values(status: DiagnosticStatus, values: dict):
    """More key -> text values at the end of a status."""
    status.values += [KeyValue(key=k, value=v) for k, v in values.items()]


def raise_level(status: DiagnosticStatus, level: str, message: str):
    """The status at ``level`` with ``message`` when it is below it now (an OK that must be a WARN)."""
    if status.level < LEVELS[level]:
        status.level, status.message = LEVELS[level], message
