"""The world core (no rclpy): maps, array state of B worlds x N robots, the step kernel."""
