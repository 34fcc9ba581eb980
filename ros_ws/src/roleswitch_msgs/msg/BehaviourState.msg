# Where a robot's role FSA is (observable for tests, logs and RViz).
std_msgs/Header header
string role_name              # role being executed
string fsa_state              # e.g. "EXPLORE", "MOVE_TO_MARKER", "COLLECT/MOVE_TO_GOAL", "INTERCEPT", "HERDING"
bool holding_mine             # electromagnet holds a mine
bool base_known               # a last-known base location is in memory
geometry_msgs/Point base_memory   # [m] last-known base position in the odom frame
geometry_msgs/Twist cmd       # [m/s, rad/s] the command issued this cycle
# The whole answer to this iteration: in lockstep the world steps from these, not from
# the hardware topics (whose messages may arrive after the answer).
bool electromagnet            # the magnet command issued this cycle
uint8 role                    # Role constant being executed; Role.NONE when dead
MarkerRequest[] marker_requests   # the marker request issued this cycle (none or one)
