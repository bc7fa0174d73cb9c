# Parameters of the sph_sim node: sph_node --params-file params.yaml
# (or ros2 run sph_ros sph_node --ros-args --params-file params.yaml, or the launch file).
# `sph_node --print-params` prints this file; `sph_node --help` lists every parameter.
# Doubles must be written with a decimal point: ROS parameters are typed.
# The key /** matches the node under any name and namespace (__ns:=/tank1, __node:=other).
/**:
  ros__parameters:
    scene: dam_break            # dam_break | tank | drop | double_dam_break, floating_box | paddle | dam_break_obstacle   (applies on ~/reset)
    dx: 0.045                   # particle spacing [m]                          (applies on ~/reset)
    solver: dfsph               # wcsph | dfsph                                 (applies on ~/reset)
    container_width: 0.0        # initial container [m]; 0 = the scene's own   (applies on ~/reset)
    container_height: 0.0
    frame_rate: 60.0            # timer rate [Hz], on the steady clock
    real_time_factor: 1.0       # simulated seconds per wall-clock second
    gravity: 9.81               # [m/s^2], along -z in the published frame
    viscosity: 0.0              # kinematic viscosity [m^2/s]
    wall_speed: 2.0             # how fast the walls travel to a new size [m/s]
    frame_id: world             # the fixed frame (REP 105: map is localisation's)
    frame_prefix: auto          # auto: the namespace (tank1/container under /tank1)
    cloud_frame: world          # world (frame_id) | container (container_frame_id)
    publish_clock: true         # simulated time on clock, for use_sim_time  (startup only)
    motion_timeout: 0.5         # [s] simulated, without container_motion before the container rests
    container_depth: 1.0        # [m] across the plane: wall_wrench = 2-D wrench x this
    rerun: "off"                # off | save:PATH | spawn | connect:URL          (startup only)
    rerun_rate: 30.0            # rerun logs per simulated second
    # Rigid bodies added to the scene (applies on ~/reset; docs/bodies.md, "Over ROS"):
    # bodies: [paddle]
    # body.paddle.kind: driven            # fixed | driven | free
    # body.paddle.shape: box              # box | circle
    # body.paddle.size: [0.1, 0.6]        # box [width, height] or circle [radius] [m]
    # body.paddle.pose: [-0.5, 0.7, 0.0]  # [x, z, angle] in the container frame, x from the floor's centre
