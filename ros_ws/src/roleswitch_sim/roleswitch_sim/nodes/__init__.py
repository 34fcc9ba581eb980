"""ROS 2 adapters: parameters in, messages <-> core calls, messages out."""
