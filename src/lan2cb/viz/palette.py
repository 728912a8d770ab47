"""Status colours shared by the GIF, the report's tree views and their legends.

The behavior tree's own statuses keep the colours of :data:`lan2cb.bt.STATUS_COLORS` (idle grey,
running blue, finished green, failed red); the pictures add ``Stopped`` (amber): a node that was
still running when the run ended (the executive marks it so in ``final_statuses`` and the last
timeline frame), which is neither a success nor a failure.
"""

from __future__ import annotations

from types import MappingProxyType
from typing import Any

from ..bt import STATUS_COLORS

STOPPED = "Stopped"
"""The status of a node that was still running when the run ended."""

_STOPPED_COLORS = ("#ffe082", "#ff8f00")
_NO_COLOR = ("#ffffff", "#9e9e9e")

STATUS_PALETTE = MappingProxyType({STOPPED: _STOPPED_COLORS, **STATUS_COLORS})
"""Fill and stroke colour (hex RGB) per status, ``Stopped`` included (read-only)."""

STATUS_MEANINGS = MappingProxyType(
    {
        "Idle": "not started yet",
        "Running": "running",
        "Success": "finished",
        "Failure": "failed",
        STOPPED: "still running when the run ended",
    }
)
"""What each status means, for legends (tooltips in the report)."""

LEGEND_ORDER = ("Idle", "Running", "Success", "Failure", STOPPED)
"""The order statuses are listed in legends."""

__all__ = [
    "LEGEND_ORDER",
    "STATUS_MEANINGS",
    "STATUS_PALETTE",
    "STOPPED",
    "legend_entries",
    "status_colors",
]


def status_colors(status: Any) -> tuple[str, str]:
    """The fill and stroke colours (hex RGB) of a node status; white and grey for an unknown one.

    Args:
        status: the status ("Idle", "Running", "Success", "Failure" or "Stopped").

    Returns:
        ``(fill, stroke)``.

    Example:
        fill, stroke = status_colors("Stopped")
    """
    return STATUS_PALETTE.get(str(status), _NO_COLOR)


def legend_entries() -> list[dict[str, str]]:
    """Every status with its colours and meaning, in legend order (then any other known status).

    Returns:
        ``[{"status", "fill", "stroke", "meaning"}, ...]``.

    Example:
        for entry in legend_entries(): print(entry["status"], entry["fill"])
    """
    names = [*LEGEND_ORDER, *(s for s in STATUS_PALETTE if s not in LEGEND_ORDER)]
    return [
        {
            "status": s,
            "fill": status_colors(s)[0],
            "stroke": status_colors(s)[1],
            "meaning": STATUS_MEANINGS.get(s, s.lower()),
        }
        for s in names
    ]
