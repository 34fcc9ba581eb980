name: map4
description: "21 mines in one marked patch close to the base"
# Units: metres, radians, iterations (one iteration = 0.1 s of robot time; a robot at
# its 0.5 m/s cruise speed moves 0.05 m per iteration, half the paper's 0.1 m thresholds).
arena: {width: 60.0, height: 45.0}          # [m] [open] big enough that the 30 m triggers do not see everything
base: {x: 30.0, y: 4.0, radius: 1.5}        # [m] bottom centre, as in Figure 1
start: {x: 6.0, y: 22.5, spacing: 1.0, heading: 0.0}   # cluster at the left side, facing the mines
hazards: {max_interval: 40000}             # [iterations] [open] uniform on [1, max] per robot
enemy:                                      # waits lower left, as in Figure 1
  x: 0.5
  y: 5.0
  speed: 0.5              # [m/s] the robots' cruise speed: a robot of their class (docs/MODEL.md, enemy)
  wait: 3000              # [iterations] 5 min at the edge after a kill or an intercept
  first_wait: 3000        # [iterations] before the first attack
  intercept_radius: 1.0   # [m] a soldier this close removes it
  kill_radius: 0.1        # [m] the paper's kill distance (centre to centre)
sensing: {range: 30.0, mine_range: 3.0}     # [m] poles vs small mines (mines must be found close up)
patches:
  - {x: 36.0, y: 10.0, radius: 3.0, mines: 21, marked: true}
