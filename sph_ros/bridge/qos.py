"""QoS of every topic, shared by the node and the tools so both ends always match.

These are the defaults: `qos_overrides.<topic>.publisher.{history,depth,reliability}`
parameters change them for the topics whose publishers accept overrides (OVERRIDABLE).
"""
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.qos_overriding_options import QoSOverridingOptions


def _qos(depth: int, durability: DurabilityPolicy,
         reliability: ReliabilityPolicy = ReliabilityPolicy.RELIABLE) -> QoSProfile:
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=depth, reliability=reliability,
                      durability=durability)


# container_size: reliable, and only the newest request matters (a flood collapses to one
# sample). DDS never matches a volatile writer with a transient-local reader, so the node
# subscribes twice: volatile for ordinary publishers, transient-local for the last size a
# latched publisher sent before the node started. Tools publish latched.
SIZE_LIVE = _qos(1, DurabilityPolicy.VOLATILE)
SIZE_LATCHED = _qos(1, DurabilityPolicy.TRANSIENT_LOCAL)
# particles: reliable (best-effort readers match too), shallow so a slow reader never stalls us
CLOUD = _qos(2, DurabilityPolicy.VOLATILE)
# container: latched, so a late viewer gets the current walls at once
CONTAINER = _qos(1, DurabilityPolicy.TRANSIENT_LOCAL)
# /clock: what rclpy's and rclcpp's time sources read (keep last 1, best effort) is matched by a
# reliable writer, which reliable readers match too
CLOCK = _qos(1, DurabilityPolicy.VOLATILE)
# /tf: what tf2_ros broadcasters use (keep last 100, reliable, volatile)
TF = _qos(100, DurabilityPolicy.VOLATILE)
# what the tools read clouds with: whatever arrives, latest first
CLOUD_READER = _qos(5, DurabilityPolicy.VOLATILE, ReliabilityPolicy.BEST_EFFORT)

# The published topics a deployment may tune (a best-effort cloud, a deeper wrench history);
# /clock, /tf and /diagnostics keep the QoS their standard readers expect.
OVERRIDABLE = ("particles", "container", "container_pose", "wall_wrench")


def overriding_options() -> QoSOverridingOptions:
    return QoSOverridingOptions.with_default_policies()
