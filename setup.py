"""ament_python / pip installable package for sph_ros.

The ROS 2 Python wheels (PyPI "ros-*" packages) live in the ``ros`` extra so that
people with a system ROS 2 install (apt + colcon) do not get a second copy.
"""
from setuptools import find_packages, setup

PACKAGE = "sph_ros"

ROS_WHEELS = [
    "ros-rclpy",
    "ros-rmw-fastrtps-cpp",  # ros-rclpy pulls in no middleware; without one `import rclpy` fails
    "ros-sensor-msgs",
    "ros-geometry-msgs",
    "ros-std-msgs",
    "ros-std-srvs",
    "ros-diagnostic-msgs",
    "ros-rosgraph-msgs",
    "ros-builtin-interfaces",
    "ros-rcl-interfaces",
    "ros-visualization-msgs",   # the bodies' outlines for RViz (body_markers)
]
# No wheels exist for tf2_msgs, launch, launch_ros or rviz2: a system ROS 2 install brings them
# (package.xml), and the node runs without them (no /tf; no launch file).

setup(
    name=PACKAGE,
    version="0.1.0",
    packages=find_packages(exclude=["test", "test.*"]),
    # the parameter file travels inside the package (sph_node --print-params finds it after any
    # install) and, for colcon users, also in share/
    package_data={PACKAGE: ["config/*.yaml"]},
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{PACKAGE}"]),
        (f"share/{PACKAGE}", ["package.xml"]),
        (f"share/{PACKAGE}/config", [f"{PACKAGE}/config/params.yaml"]),
        (f"share/{PACKAGE}/launch", ["launch/sph_sim.launch.py"]),
        (f"share/{PACKAGE}/rviz", ["rviz/sph_sim.rviz"]),
    ],
    python_requires=">=3.10",
    install_requires=[
        "numpy>=1.24",
        "numba>=0.59",
        # numba's TBB threading layer (sph_ros/core/numba_config.py); wheels exist for x86-64
        "tbb>=2021.6; platform_machine == 'x86_64' or platform_machine == 'AMD64'",
        "rerun-sdk==0.41.*",
    ],
    extras_require={
        "ros": ROS_WHEELS,
        "test": ["pytest>=7", "pytest-timeout", "pyyaml", "hypothesis"],
        "bench": ["matplotlib"],
    },
    zip_safe=True,
    maintainer="sph_ros developers",
    maintainer_email="sph_ros@example.com",
    description="2-D SPH liquid in a resizable container, as a ROS 2 node with rerun recording",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "sph_run = sph_ros.cli.run:main",
            "sph_node = sph_ros.node:run",
            "sph_resize = sph_ros.cli.resize:main",
            "sph_listen = sph_ros.cli.listen:main",
            "sph_demo = sph_ros.cli.demo:main",
            "sph_motion = sph_ros.cli.motion:main",
            "sph_bench = sph_ros.bench.__main__:main",
            "sph_ctl = sph_ros.cli.ctl:main",
            "sph_render = sph_ros.cli.render:main",
        ],
    },
)
