"""sph_ros: a 2-D SPH liquid in a resizable container, as a ROS 2 node."""
__version__ = "0.1.0"
