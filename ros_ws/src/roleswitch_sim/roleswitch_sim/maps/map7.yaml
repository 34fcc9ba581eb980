name: map7
description: "35 single-mine patches: every mine alone (generated once, seed 7)"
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
  - {x: 30.95, y: 13.28, radius: 0.5, mines: 1, marked: false}
  - {x: 44.04, y: 10.54, radius: 0.5, mines: 1, marked: false}
  - {x: 39.44, y: 20.8, radius: 0.5, mines: 1, marked: false}
  - {x: 20.32, y: 25.76, radius: 0.5, mines: 1, marked: false}
  - {x: 20.79, y: 11.17, radius: 0.5, mines: 1, marked: false}
  - {x: 34.98, y: 36.94, radius: 0.5, mines: 1, marked: false}
  - {x: 22.95, y: 15.81, radius: 0.5, mines: 1, marked: false}
  - {x: 43.1, y: 41.17, radius: 0.5, mines: 1, marked: false}
  - {x: 57.05, y: 9.63, radius: 0.5, mines: 1, marked: false}
  - {x: 52.34, y: 18.14, radius: 0.5, mines: 1, marked: false}
  - {x: 23.77, y: 12.12, radius: 0.5, mines: 1, marked: false}
  - {x: 30.34, y: 36.56, radius: 0.5, mines: 1, marked: false}
  - {x: 25.23, y: 28.36, radius: 0.5, mines: 1, marked: false}
  - {x: 43.56, y: 21.03, radius: 0.5, mines: 1, marked: false}
  - {x: 39.91, y: 10.2, radius: 0.5, mines: 1, marked: false}
  - {x: 30.57, y: 28.49, radius: 0.5, mines: 1, marked: false}
  - {x: 36.13, y: 18.49, radius: 0.5, mines: 1, marked: false}
  - {x: 49.78, y: 32.46, radius: 0.5, mines: 1, marked: false}
  - {x: 39.01, y: 38.63, radius: 0.5, mines: 1, marked: false}
  - {x: 47.18, y: 18.08, radius: 0.5, mines: 1, marked: false}
  - {x: 24.08, y: 25.11, radius: 0.5, mines: 1, marked: false}
  - {x: 19.57, y: 31.39, radius: 0.5, mines: 1, marked: false}
  - {x: 48.58, y: 28.06, radius: 0.5, mines: 1, marked: false}
  - {x: 41.2, y: 23.97, radius: 0.5, mines: 1, marked: false}
  - {x: 51.6, y: 41.06, radius: 0.5, mines: 1, marked: false}
  - {x: 36.96, y: 31.25, radius: 0.5, mines: 1, marked: false}
  - {x: 33.43, y: 31.4, radius: 0.5, mines: 1, marked: false}
  - {x: 20.36, y: 34.89, radius: 0.5, mines: 1, marked: false}
  - {x: 29.14, y: 22.54, radius: 0.5, mines: 1, marked: false}
  - {x: 32.35, y: 38.95, radius: 0.5, mines: 1, marked: false}
  - {x: 56.31, y: 13.28, radius: 0.5, mines: 1, marked: false}
  - {x: 27.33, y: 24.97, radius: 0.5, mines: 1, marked: false}
  - {x: 41.56, y: 17.2, radius: 0.5, mines: 1, marked: false}
  - {x: 18.16, y: 22.66, radius: 0.5, mines: 1, marked: false}
  - {x: 56.12, y: 32.17, radius: 0.5, mines: 1, marked: false}
