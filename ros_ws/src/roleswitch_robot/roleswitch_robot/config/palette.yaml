# Barcode palette and code table, shared by the world's camera renderer and the robot's
# detector (roleswitch_robot.vision). Edit it for your own poles and lighting.
#
# colors: rgb is what the renderer paints; hsv_low / hsv_high is the OpenCV HSV box the
#   detector accepts (H 0-179, S and V 0-255). Hues are 30 OpenCV units (60 deg) apart and
#   red is left out, so no range wraps around H = 0.
# codes: the three bands of each object kind's pole, top to bottom. Adjacent bands differ,
#   so every band boundary is visible, and no two adjacent bands blend (as a lens blurs or
#   a Bayer sensor demosaics their boundary) into a third palette colour: magenta over
#   yellow blends through orange, orange over cyan through yellow, which broke the ENEMY
#   and MINE codes of an earlier palette (load_palette warns of such a pair).
#   ORANGE is a deep orange (H 11) so over-exposure (R clips, G grows) keeps it off YELLOW. Kinds are those of roleswitch_msgs/Blob; add more
#   (e.g. ROBOT_3) with any unused triple.
# pole: band_height [m] of each band, radius [m] of the pole, base_height [m] of the lowest
#   band's bottom above the floor.
colors:
  ORANGE:  {rgb: [255, 96, 0],    hsv_low: [4, 140, 60],   hsv_high: [19, 255, 255]}
  YELLOW:  {rgb: [255, 255, 0],   hsv_low: [21, 120, 60],  hsv_high: [42, 255, 255]}
  GREEN:   {rgb: [0, 200, 0],     hsv_low: [46, 120, 60],  hsv_high: [76, 255, 255]}
  CYAN:    {rgb: [0, 220, 220],   hsv_low: [80, 120, 60],  hsv_high: [98, 255, 255]}
  BLUE:    {rgb: [0, 64, 255],    hsv_low: [100, 120, 60], hsv_high: [130, 255, 255]}
  MAGENTA: {rgb: [230, 0, 230],   hsv_low: [134, 120, 60], hsv_high: [176, 255, 255]}
codes:
  ENEMY:       [MAGENTA, GREEN, MAGENTA]
  BASE:        [BLUE, YELLOW, BLUE]
  MINE:        [ORANGE, BLUE, ORANGE]
  MARKER:      [GREEN, MAGENTA, GREEN]
  ROBOT_ALIVE: [CYAN, GREEN, CYAN]
  ROBOT_DEAD:  [YELLOW, BLUE, YELLOW]
pole:
  band_height: 0.2    # [m] 3 bands = 0.6 m: ~11 px tall at 10 m on the default 320x240 camera
  radius: 0.1         # [m] ~4 px wide at 10 m
  base_height: 0.2    # [m] bands from 0.2 to 0.8 m: centred on the camera (0.5 m), so a pole
                      # is whole in the picture from 0.48 m on (robots touch at 0.5 m)
