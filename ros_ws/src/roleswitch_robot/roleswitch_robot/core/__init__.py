"""The pure decision core of a roleswitch robot: no rclpy, no message types.

Everything is array-shaped and compiled with numba (`jit.py`): one robot is a row of
floats (`robot.py` layout), what it perceives this iteration is a percept row
(`percept.py`), and the same functions run inside the fast engine (many worlds, many
robots, one compiled loop) and inside one robot's ROS nodes.
"""
