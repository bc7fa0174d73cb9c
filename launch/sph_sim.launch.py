"""Start the sph_sim node (and, on request, RViz2 on its topics) in a colcon workspace.

    ros2 launch sph_ros sph_sim.launch.py
    ros2 launch sph_ros sph_sim.launch.py namespace:=tank1 use_sim_time:=true rviz:=true
    ros2 launch sph_ros sph_sim.launch.py params_file:=/path/to/my.yaml

Arguments:
    namespace      the node's namespace (its topics, services and container frame follow it)
    use_sim_time   the node's and RViz's clocks follow /clock (the node publishes it)
    params_file    a parameter file (default: the installed config/params.yaml, keyed /**)
    clock_topic    where the simulated time goes (default /clock, what every use_sim_time node
                   reads; give each of several instances its own, e.g. clock, which resolves
                   in the namespace)
    rviz           also start RViz2 with the installed view (rviz/sph_sim.rviz), in the same
                   namespace: the view's topics are relative names
"""
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument
from launch.conditions import IfCondition
from launch.substitutions import LaunchConfiguration, PathJoinSubstitution
from launch_ros.actions import Node
from launch_ros.parameter_descriptions import ParameterValue
from launch_ros.substitutions import FindPackageShare

PACKAGE = "sph_ros"


def generate_launch_description() -> LaunchDescription:
    share = FindPackageShare(PACKAGE)
    namespace = LaunchConfiguration("namespace")
    use_sim_time = ParameterValue(LaunchConfiguration("use_sim_time"), value_type=bool)
    return LaunchDescription([
        DeclareLaunchArgument("namespace", default_value="",
                              description="namespace of the node, its topics and its frame"),
        DeclareLaunchArgument("use_sim_time", default_value="false",
                              description="run the node's and RViz's clocks on /clock"),
        DeclareLaunchArgument("params_file",
                              default_value=PathJoinSubstitution([share, "config",
                                                                  "params.yaml"]),
                              description="parameter file (keyed /**)"),
        DeclareLaunchArgument("clock_topic", default_value="/clock",
                              description="topic of the simulated time"),
        DeclareLaunchArgument("rviz", default_value="false",
                              description="also start RViz2 with the package's view"),
        Node(package=PACKAGE, executable="sph_node", name="sph_sim", namespace=namespace,
             parameters=[LaunchConfiguration("params_file"), {"use_sim_time": use_sim_time}],
             remappings=[("clock", LaunchConfiguration("clock_topic"))],
             output="screen", emulate_tty=True),
        Node(package="rviz2", executable="rviz2", name="rviz2", namespace=namespace,
             arguments=["-d", PathJoinSubstitution([share, "rviz", "sph_sim.rviz"])],
             parameters=[{"use_sim_time": use_sim_time}],
             remappings=[("/clock", LaunchConfiguration("clock_topic"))],
             condition=IfCondition(LaunchConfiguration("rviz")), output="screen"),
    ])
