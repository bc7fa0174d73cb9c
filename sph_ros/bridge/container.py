"""The container on the wire: incoming size requests and the outgoing wall outline.

A request is checked in two stages. `check_size_message` needs nothing but the message and the
largest allowed side; `check_fits` then asks the simulation, which knows the liquid's area and
clamps sizes too small to hold it. The node refuses a size the simulation would clamp (rather
than silently moving the walls somewhere else); its subscription runs both, so a refused
request never displaces a valid one waiting for the next frame, and `apply_size` runs the
second again when the frame applies it (the parameters may have changed in between).
"""
from __future__ import annotations

import math

from geometry_msgs.msg import Point32, PolygonStamped, Vector3


def check_size_message(msg: Vector3, max_side: float) -> tuple[float, float]:
    """(width, height) from a Vector3 (x = width, y = height, z ignored) or ValueError why not."""
    size = (msg.x, msg.y)
    for name, v in zip(("width", "height"), size):
        if not math.isfinite(v):
            raise ValueError(f"container {name} {v!r} is not a finite number")
        if v <= 0.0:
            raise ValueError(f"container {name} {v:g} m must be > 0")
        if v > max_side:
            raise ValueError(f"container {name} {v:g} m exceeds max_container_size {max_side:g} m")
    return float(size[0]), float(size[1])


def check_fits(sim, width: float, height: float) -> None:
    """ValueError when the simulation refuses (width, height) or would have to clamp it."""
    allowed = sim.allowed_size(width, height)
    if allowed.clamped:
        raise ValueError(f"container {width:g} x {height:g} m is too small (the simulation "
                         f"would clamp it: {allowed.clamped})")


def apply_size(sim, width: float, height: float):
    """Send the walls to (width, height), or raise ValueError and leave the target unchanged
    when the simulation refuses the size or would have to clamp it."""
    check_fits(sim, width, height)
    return sim.resize(width, height)


def container_polygon(header, width: float, height: float) -> PolygonStamped:
    """The walls as the rectangle (0,0) -> (W,0) -> (W,H) -> (0,H) in the x-z plane (z up)."""
    corners = ((0.0, 0.0), (width, 0.0), (width, height), (0.0, height))
    msg = PolygonStamped(header=header)
    msg.polygon.points = [Point32(x=float(x), y=0.0, z=float(z)) for x, z in corners]
    return msg
