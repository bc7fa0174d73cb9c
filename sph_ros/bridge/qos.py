"""QoS of every topic, shared by the node and the tools so both ends always match."""
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy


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
# what the tools read clouds with: whatever arrives, latest first
CLOUD_READER = _qos(5, DurabilityPolicy.VOLATILE, ReliabilityPolicy.BEST_EFFORT)
