"""The node's moving-container topics in this process: a poke acts while pokes arrive and
stops after poke_timeout; a malformed twist or poke is refused and changes nothing; the cloud
can be published in the container frame."""
import math

import numpy as np
import pytest
from geometry_msgs.msg import PointStamped, TwistStamped
from sensor_msgs.msg import PointCloud2

from sph_ros.bridge import qos
from sph_ros.bridge.pointcloud import read_cloud
from test_node import Harness  # noqa: F401  (the fixture below builds one)

pytestmark = [pytest.mark.timeout(90), pytest.mark.ros]


@pytest.fixture
def ros(ros_domain_id):
    h = Harness(ros_domain_id)
    yield h
    h.close()


def test_poke_acts_while_it_arrives_and_stops_after_its_timeout(ros):
    node = ros.sim_node(poke_timeout=0.3, poke_strength=-20.0, poke_radius=0.3)
    pub = ros.helper().create_publisher(PointStamped, "poke", 10)
    assert ros.spin_until(lambda: pub.get_subscription_count() > 0)
    msg = PointStamped()
    msg.point.x, msg.point.z = 0.5, 0.5          # world = container frame at the start
    pub.publish(msg)
    assert ros.spin_until(lambda: node.sim.interaction is not None)
    it = node.sim.interaction
    # the node's strength draws in when negative; the core's convention is the opposite sign
    assert (it.x, it.y, it.radius, it.strength) == pytest.approx((0.5, 0.5, 0.3, 20.0))
    assert ros.spin_until(lambda: node.sim.interaction is None, timeout=5.0)
    bad = PointStamped()
    bad.point.x = math.inf
    pub.publish(bad)
    ros.spin_frames(node, 5)
    assert node.sim.interaction is None


def test_a_poke_radius_above_max_container_size_pokes_with_that(ros):
    node = ros.sim_node(poke_radius=500.0)        # allowed: (0, 10000] m
    pub = ros.helper().create_publisher(PointStamped, "poke", 10)
    assert ros.spin_until(lambda: pub.get_subscription_count() > 0)
    msg = PointStamped()
    msg.point.x, msg.point.z = 0.5, 0.5
    pub.publish(msg)
    assert ros.spin_until(lambda: node.sim.interaction is not None)
    assert node.sim.interaction.radius == node.sim.config.max_container_size == 100.0


def test_malformed_twists_change_nothing(ros):
    node = ros.sim_node()
    pub = ros.helper().create_publisher(TwistStamped, "container_motion", 10)
    assert ros.spin_until(lambda: pub.get_subscription_count() > 0)
    before = node.sim.frame.snapshot()
    for field, value in (("x", math.nan), ("z", 1e9)):
        msg = TwistStamped()
        setattr(msg.twist.linear, field, value)
        pub.publish(msg)
    assert ros.spin_until(lambda: node.motion.rejected == 2)
    assert node.sim.frame.snapshot() == before
    ros.spin_frames(node, 3)                       # and the simulation goes on


def test_cloud_in_the_container_frame(ros):
    node = ros.sim_node(cloud_frame="container")
    node.sim.set_container_state(position=(5.0, 2.0), angle=0.5)
    clouds = []
    ros.helper().create_subscription(PointCloud2, "particles", clouds.append, qos.CLOUD_READER)
    assert ros.spin_until(lambda: clouds)
    pts = read_cloud(clouds[-1])
    assert clouds[-1].header.frame_id == "container"
    # origin at the pivot (the floor centre of the 2 m tank): x in [-1, 1], z in [0, 1.5]
    assert pts["x"].min() >= -1.0 and pts["x"].max() <= 1.0 and pts["z"].min() >= 0.0
    assert np.isfinite(pts.view(np.float32)).all()
