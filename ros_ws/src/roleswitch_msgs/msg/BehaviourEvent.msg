# Something a robot's behaviour or the world reports; rewards are derived from these.
uint8 MINE_PICKED=0
uint8 MINE_DELIVERED=1        # dropped in the basket at the base (reward event)
uint8 ROBOT_FIXED=2           # this robot repaired a dead robot (reward event when MECHANIC)
uint8 MARKER_PLACED=3
uint8 MARKER_REMOVED=4
uint8 ENEMY_INTERCEPTED=5
uint8 KILLED=6                # this robot was killed by the enemy
uint8 STUCK=7                 # this robot hit a terrain hazard
uint8 REPAIRED=8              # this robot was repaired by a mechanic

std_msgs/Header header
uint8 event                   # one of the constants above
string event_name             # the constant's name, e.g. "MINE_DELIVERED"
uint32 object_id              # the mine, robot or marker concerned (0 if none)
uint64 iteration              # world iteration at which it happened
