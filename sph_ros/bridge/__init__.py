"""sph_ros.bridge: everything between the numpy simulation and its consumers.

One idea per module:
    pointcloud   simulation state <-> sensor_msgs/PointCloud2 (numpy, one copy)
    container    container_size messages -> checked sizes; the container as PolygonStamped
    diagnostics  a dict of scalars -> diagnostic_msgs/DiagnosticArray
    parameters   ROS parameter descriptors built from the SimConfig field metadata
    qos          the QoS of every topic, shared by the node and the tools
    pacing       simulated time against wall time: late frames, lag, achieved real-time factor
    rerun_log    logging the simulation to a rerun recording (and nothing else)
"""
