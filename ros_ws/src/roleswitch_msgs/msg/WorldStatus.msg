# The state of the whole world (simulation only).
std_msgs/Header header
string map_name
uint64 iteration              # iterations since the run started
uint32 mines_total
uint32 mines_left             # mines not yet delivered to the base
uint32 mines_delivered
uint32 deaths                 # kills + hazards so far
uint32 repairs
uint32 intercepts
bool finished                 # all mines delivered, or every robot dead, or the cap reached
bool cleared                  # all mines delivered
string[] robot_names          # namespaces, e.g. ["robot1", "robot2"]
uint8[] robot_states          # RobotStatus.state of each robot
uint8[] robot_roles           # Role.role of each robot (NONE when dead)
geometry_msgs/Pose2D[] robot_poses   # [m, m, rad] world frame
geometry_msgs/Pose2D enemy_pose      # [m, m, rad]
bool enemy_active             # the enemy is hunting (false while it waits at the edge)
bool dead_pole                # the operator's dead-robot pole stands
geometry_msgs/Point dead_pole_position   # [m] world frame, where it stands (or last stood)
