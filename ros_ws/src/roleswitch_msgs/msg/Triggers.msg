# The four boolean perceptual triggers of Martinson & Arkin (2003) §3, with their raw sums.
std_msgs/Header header       # stamp of the blobs they were computed from
bool detect_enemy            # an enemy within detect_range
bool is_invasion             # sum over enemies of 10000/d^2 > 10000/safety_margin^2
bool detect_dead             # a dead robot within detect_range
bool is_dieoff               # sum over dead robots of 10000/d^2 > 10000/safety_margin^2
float32 enemy_sum            # [1/m^2 * 10000] sum of 10000/d^2 over detected enemies
float32 dead_sum             # [1/m^2 * 10000] sum of 10000/d^2 over detected dead robots
float32 threshold            # [1/m^2 * 10000] 10000/safety_margin^2
float32 detect_range         # [m] detection range used (30 m in the paper)
