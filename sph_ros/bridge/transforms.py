"""The node's frames in TF: their names, and world -> container as a transform.

Frames (REP 103 axes, REP 105 names): `frame_id` is the fixed world frame (`world` by default:
`map` belongs to localisation), shared by every instance in a ROS graph. The container's frame
(origin at its pivot, x along the floor, z up the left wall) is the instance's own, so its name
carries a prefix: `frame_prefix` "auto" takes the node's namespace (/tank1/sph_sim broadcasts
`tank1/container`, a node in the root namespace plain `container`), any other value is used as
it is ("" for none). The same transform goes out on `container_pose` as a PoseStamped. Each
rigid body has a frame of its own below the container's, `body/NAME` after the same prefix
(`tank1/body/paddle`), which `body/NAME/pose` also carries.

tf2_msgs (TFMessage, the type of /tf) comes with every ROS 2 install but has no Python wheel;
without it the node publishes no /tf and says so once.
"""
from __future__ import annotations

from dataclasses import dataclass

from geometry_msgs.msg import TransformStamped

from sph_ros.bridge.motion import orientation

try:
    from tf2_msgs.msg import TFMessage
except ImportError:   # a pip install: no wheel exists
    TFMessage = None

AUTO_PREFIX = "auto"


def check_frame_name(name: str, what: str = "frame") -> None:
    """ValueError unless `name` is a frame name tf2 takes: not empty, no leading '/', no spaces."""
    if not name:
        raise ValueError(f"{what} must not be empty")
    if name.startswith("/"):
        raise ValueError(f"{what} {name!r} must not start with '/' (tf2 frame names have none)")
    if any(c.isspace() for c in name):
        raise ValueError(f"{what} {name!r} must not contain spaces")


def check_prefix(prefix: str) -> None:
    """ValueError unless `prefix` is "auto", "" or text a frame name may start with."""
    if prefix not in (AUTO_PREFIX, ""):
        check_frame_name(prefix, "frame_prefix")


def namespace_prefix(namespace: str) -> str:
    """'tank1/' for the namespace /tank1, 'a/b/' for /a/b, '' for the root namespace."""
    ns = namespace.strip("/")
    return f"{ns}/" if ns else ""


@dataclass(frozen=True)
class FrameNames:
    world: str        # the fixed frame: the cloud (by default), the walls, the pose, commands
    container: str    # the container's frame, prefixed: the wrench, the cloud on request
    prefix: str = ""  # what the instance's own frames start with

    def body(self, name: str) -> str:
        """The frame of rigid body `name` (BODY_FRAME, prefixed), a child of the container's:
        origin at its centroid, axes turning with it."""
        return f"{self.prefix}{BODY_FRAME}/{name}"


BODY_FRAME = "body"


def frame_names(frame_id: str, container_frame_id: str, prefix: str,
                namespace: str) -> FrameNames:
    """The frame names one instance publishes in, from its parameters and namespace."""
    chosen = namespace_prefix(namespace) if prefix == AUTO_PREFIX else prefix
    return FrameNames(world=frame_id, container=chosen + container_frame_id, prefix=chosen)


def container_transform(header, child_frame_id: str, sim) -> TransformStamped:
    """The container's frame (origin at the pivot) in header.frame_id, the world."""
    s = sim.container_state
    t = TransformStamped(header=header, child_frame_id=child_frame_id)
    t.transform.translation.x = float(s.position[0])
    t.transform.translation.z = float(s.position[1])
    t.transform.rotation = orientation(s.angle)
    return t


def tf_message(transforms):
    """A tf2_msgs/TFMessage of `transforms`; RuntimeError where tf2_msgs is not installed."""
    if TFMessage is None:
        raise RuntimeError("tf2_msgs is not installed: no TFMessage to publish on /tf")
    return TFMessage(transforms=list(transforms))
