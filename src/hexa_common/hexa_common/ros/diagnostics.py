"""/diagnostics in both directions: the statuses the nodes send, and their values read back.

Every value travels as text (diagnostic_msgs/KeyValue). Readers get a status's values as a
dict, with its level and message under `_level` and `_message`.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue

from hexa_common.ros.conversions import time_from_ns


def diagnostic_status(name: str, hardware_id: str, level: bytes, message: str,
                      values: Mapping[str, object]) -> DiagnosticStatus:
    """One status; every value is sent as text, as the message requires."""
    status = DiagnosticStatus(level=level, name=name, message=message, hardware_id=hardware_id)
    status.values = [KeyValue(key=str(k), value=str(v)) for k, v in values.items()]
    return status


def diagnostics_msg(
    stamp_ns: int, name: str, hardware_id: str, level: bytes, message: str, *, values: Mapping[str, object],
) -> DiagnosticArray:
    """A one-status DiagnosticArray."""
    array = DiagnosticArray()
    array.header.stamp = time_from_ns(stamp_ns)
    array.status = [diagnostic_status(name, hardware_id, level, message, values)]
    return array


def status_values(status: Any) -> dict[str, str]:
    """The key/value pairs of one DiagnosticStatus, with its level and message as `_level`, `_message`."""
    level = status.level[0] if isinstance(status.level, bytes) else status.level
    return {kv.key: kv.value for kv in status.values} | {'_level': str(level), '_message': status.message}


def diagnostic_values(array: Any, name_contains: str = '') -> dict[str, str]:
    """The key/value pairs of the first status in a DiagnosticArray whose name matches."""
    for status in array.status:
        if name_contains in status.name:
            return status_values(status)
    return {}
