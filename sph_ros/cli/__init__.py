"""Command-line tools: sph_run (no ROS), and sph_resize, sph_listen, sph_demo for people without
the ros2 CLI (their shared ROS helpers are in rostools.py, so sph_run never imports rclpy)."""
