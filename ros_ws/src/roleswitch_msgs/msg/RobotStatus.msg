# Alive or dead, and why (published by the world in simulation, by the robot on hardware).
uint8 ALIVE=0
uint8 KILLED=1                # killed by the enemy (robot within kill radius)
uint8 STUCK=2                 # stopped by a terrain hazard (mud pit)

std_msgs/Header header
uint8 state                   # ALIVE, KILLED or STUCK
bool alive                    # state == ALIVE
string colour                 # colour the robot shows: "blue" alive, "yellow" dead
bool holding_mine             # carrying a mine on the electromagnet
uint64 iteration              # world iteration
uint32 event_count            # BehaviourEvents the world published with this stamp (simulation; 0 on hardware)
uint32 trial                  # simulation: the training trial this iteration belongs to (0 = the first)
