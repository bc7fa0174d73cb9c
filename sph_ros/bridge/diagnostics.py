"""A flat dict of scalars as one diagnostic_msgs/DiagnosticStatus inside a DiagnosticArray."""
from __future__ import annotations

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue

LEVELS = {"ok": DiagnosticStatus.OK, "warn": DiagnosticStatus.WARN,
          "error": DiagnosticStatus.ERROR}


def status_name(node_name: str) -> str:
    """The status a node reports under its fully qualified name ("/tank1/sph_sim: simulation"),
    so several instances on one /diagnostics stay apart; sph_ctl looks for it."""
    return f"{node_name}: simulation"


def _text(value) -> str:
    if isinstance(value, float):
        return f"{value:.6g}"
    return str(value)


def diagnostic_array(header, name: str, hardware_id: str, level: str, message: str,
                     values: dict) -> DiagnosticArray:
    status = DiagnosticStatus(level=LEVELS[level], name=name, hardware_id=hardware_id,
                              message=message,
                              values=[KeyValue(key=k, value=_text(v)) for k, v in values.items()])
    return DiagnosticArray(header=header, status=[status])
