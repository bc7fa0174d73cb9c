"""python -m sph_ros.node: the same as the console script sph_node."""
from sph_ros.node.command import run

run()
