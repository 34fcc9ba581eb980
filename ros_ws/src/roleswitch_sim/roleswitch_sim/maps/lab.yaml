name: lab
description: "The 12 ft x 16 ft lab of section 7: a mine pole with metal objects, a base pole, a human-driven (here scripted) enemy, the operator's dead-robot pole"
arena: {width: 4.877, height: 3.658}        # [m] 16 ft x 12 ft
base: {x: 0.6, y: 0.6, radius: 0.5}         # [m] base pole in a corner
start: {x: 1.0, y: 1.9, spacing: 0.7, heading: 0.0}
hazards: {max_interval: 1000000}            # [iterations] no mud pits in the lab: the operator's pole plays the dead robot
enemy:                                      # an AmigoBot driven by a human in the paper; scripted here
  x: 4.8
  y: 3.5
  speed: 0.2              # [m/s] a cautious teleoperated AmigoBot
  wait: 600               # [iterations] 1 min before the operator drives it in again
  first_wait: 600
  intercept_radius: 0.6   # [m] the operator removes it before robots touch it
  kill_radius: 0.1        # [m]
sensing: {range: 30.0, mine_range: 6.0}     # [m] no markers on real robots: the mine pole is visible from anywhere
# the real robots of section 7: the mine pole seen across the lab, no markers; and no arena in
# the visited map (arena_width/height 0): a real robot's odom frame starts where it stands, not
# at the lab's corner, so robot.sh's robots know no arena, and their twin here knows none either
robot: {mine_range: 6.0, use_markers: 0.0, arena_width: 0.0, arena_height: 0.0}
dead_pole: {enabled: true, x: 2.4, y: 3.2}  # [m] where the operator places the dead-robot pole
patches:
  - {x: 4.1, y: 0.9, radius: 0.3, mines: 4, marked: false}   # metal objects on the platform around the mine pole
