"""sph_ros.bridge: everything between the numpy simulation and its consumers.

One idea per module:
    pointcloud   simulation state <-> sensor_msgs/PointCloud2 (numpy, one copy)
    container    container_size messages -> checked sizes; the container as PolygonStamped
    motion       container_motion twists and pokes in, pose and wrench out
    diagnostics  a dict of scalars -> diagnostic_msgs/DiagnosticArray
    parameters   ROS parameter descriptors built from the SimConfig field metadata
    qos          the QoS of every topic, shared by the node and the tools
    clock        simulated time: the node's timeline across rebuilds, stamps, /clock
    transforms   the frame names of an instance and the world -> container transform (TF)
    compat       the rclpy API used, the same on Jazzy and Kilted (and Humble's names)
    pacing       simulated time against wall time: late frames, lag, achieved real-time factor
    rerun_log    logging the simulation to a rerun recording (and nothing else)
"""
