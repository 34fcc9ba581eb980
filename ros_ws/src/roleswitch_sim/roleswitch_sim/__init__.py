"""roleswitch world: pure simulation core and fast engine (no rclpy) plus thin ROS 2 nodes in .nodes."""
