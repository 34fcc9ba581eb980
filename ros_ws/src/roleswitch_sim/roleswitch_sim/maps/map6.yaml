name: map6
description: "16 mines in one unmarked patch behind an obstacle field"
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
  - {x: 52.0, y: 30.0, radius: 2.5, mines: 16, marked: false}
obstacles:   # an obstacle field between the start and the patch (generated once, seed 6)
  - {x: 37.8, y: 35.95, radius: 0.69}
  - {x: 21.85, y: 8.02, radius: 0.8}
  - {x: 28.11, y: 33.83, radius: 0.62}
  - {x: 37.1, y: 17.27, radius: 0.88}
  - {x: 35.89, y: 22.08, radius: 0.72}
  - {x: 34.46, y: 14.56, radius: 0.73}
  - {x: 34.57, y: 36.71, radius: 0.6}
  - {x: 16.79, y: 35.21, radius: 0.88}
  - {x: 27.36, y: 11.19, radius: 0.52}
  - {x: 33.05, y: 17.9, radius: 0.97}
  - {x: 31.66, y: 14.83, radius: 0.79}
  - {x: 24.81, y: 39.71, radius: 0.95}
  - {x: 29.44, y: 29.92, radius: 0.82}
  - {x: 38.17, y: 41.2, radius: 0.42}
  - {x: 24.84, y: 28.46, radius: 0.58}
  - {x: 31.67, y: 11.05, radius: 0.93}
  - {x: 23.37, y: 14.67, radius: 0.69}
  - {x: 18.14, y: 15.14, radius: 0.92}
  - {x: 34.95, y: 8.43, radius: 0.87}
  - {x: 14.51, y: 19.32, radius: 0.94}
  - {x: 15.61, y: 22.38, radius: 0.85}
  - {x: 43.38, y: 38.34, radius: 0.8}
  - {x: 40.69, y: 23.2, radius: 0.9}
  - {x: 37.88, y: 25.57, radius: 0.68}
  - {x: 37.52, y: 13.85, radius: 0.41}
  - {x: 17.7, y: 28.04, radius: 0.62}
  - {x: 21.69, y: 23.35, radius: 0.96}
  - {x: 23.17, y: 35.36, radius: 0.59}
  - {x: 33.78, y: 41.01, radius: 0.95}
  - {x: 25.95, y: 24.59, radius: 0.88}
  - {x: 42.1, y: 17.89, radius: 0.4}
  - {x: 32.4, y: 22.35, radius: 0.87}
  - {x: 32.77, y: 28.62, radius: 0.49}
  - {x: 32.88, y: 31.85, radius: 0.48}
  - {x: 38.98, y: 10.84, radius: 0.77}
  - {x: 18.11, y: 40.08, radius: 0.95}
  - {x: 22.29, y: 32.22, radius: 0.44}
  - {x: 42.19, y: 10.85, radius: 0.91}
  - {x: 38.49, y: 29.71, radius: 0.72}
  - {x: 14.98, y: 13.89, radius: 0.62}
  - {x: 15.56, y: 41.76, radius: 0.86}
  - {x: 42.49, y: 31.82, radius: 0.61}
  - {x: 16.26, y: 10.52, radius: 0.71}
  - {x: 14.91, y: 25.86, radius: 0.49}
  - {x: 25.65, y: 15.58, radius: 0.53}
