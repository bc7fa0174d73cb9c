import os
import sys

# Tests run from a source checkout as well as from an installed package.
sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


# ---- ROS node tests (test_node*.py) ------------------------------------------------------------
import itertools  # noqa: E402

import pytest  # noqa: E402

# rcl reads these when a context is initialised: set them before any test creates one
os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
os.environ.setdefault("RERUN_ANALYTICS", "0")   # quiet `rerun rrd verify`
_domain_offsets = itertools.count()


def allocate_domain_id() -> int:
    """A ROS_DOMAIN_ID no other test of this run has: spread by process id, then one per call,
    so parallel runs on the same machine do not hear each other."""
    return 1 + (os.getpid() * 13 + next(_domain_offsets)) % 100


@pytest.fixture
def ros_domain_id() -> int:
    """A ROS_DOMAIN_ID of this test alone."""
    return allocate_domain_id()
