"""roleswitch robot: pure decision core (no rclpy) plus thin ROS 2 nodes in .nodes."""
