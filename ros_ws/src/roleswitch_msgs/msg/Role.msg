# A role command (role_selector -> behaviour) or the role a robot is playing.
uint8 FORAGER=0
uint8 SOLDIER=1
uint8 MECHANIC=2
uint8 NONE=255                # robot dead: no role is running

std_msgs/Header header
uint8 role                    # FORAGER, SOLDIER, MECHANIC or NONE
string role_name              # "FORAGER", "SOLDIER", "MECHANIC" or "NONE"
string state_name             # Q-learner state, e.g. "DE1-II0-DD0-ID0/FORAGER"
string reason                 # why the learner was consulted: "event", "triggers", "timeout", "start", "repair"
bool explored                 # true when the role was chosen at random (exploration)
uint64 iteration              # world iteration of the decision
