# A forager's request to the world to drop or pick up a visual marker (simulation).
uint8 PLACE=0
uint8 REMOVE=1
std_msgs/Header header
uint8 action                  # PLACE or REMOVE
geometry_msgs/Point position  # [m] where, in the robot's odom frame (PLACE); ignored for REMOVE
uint32 marker_id              # the marker to remove (REMOVE); 0 = the nearest one within reach
