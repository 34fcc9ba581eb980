# Parameters of the per-robot nodes (`--params-file`), for every robot namespace: the
# robot of the paper's section 7 lab (scripts/robot.sh on a Pioneer). Each node takes the
# keys it declares and ignores the rest.
#
# Every key is under `/**:` on purpose. ROS 2 gives a node-specific section
# (`/**/role_selector:`) precedence over a `-p name:=value` on the command line, whatever
# their order, so a `-p policy:=...` would be silently ignored. Under `/**:` the command
# line wins, and a later `--params-file` overrides an earlier one (scripts/sim.sh adds the
# map's robot parameters that way: `roleswitch_sim robot_params --map M`).
/**:
  ros__parameters:
    dt: 0.1                 # [s] one world iteration (sim stamps are iteration * dt)
    detect_range: 30.0      # [m] Detect_Enemy / Detect_Dead (the paper's 30 m)
    safety_margin: 3.0      # [m] Is_Invasion / Is_DieOff: one object this close is enough
    mine_range: 6.0         # [m] the lab's mine pole is visible from anywhere (engine maps: 3 m)
    use_markers: 0.0        # the paper's real robots used no markers (a marker pole under the robot is unseen)
    # blob_detector
    palette: ""             # '' = the installed roleswitch_robot/config/palette.yaml
    mount_height: 0.5       # [m] camera lens above the floor
    tilt: 0.0               # [rad] pitch down
    read_cut_ends: true     # read a pole whose top/bottom band leaves the frame (a mine in the last 0.5 m)
    # role_selector
    controller: qlearn      # qlearn | handcoded | fixed
    role: FORAGER           # start role (the only role of a fixed controller)
    policy: ""              # policy YAML ('' = a fresh random table)
    learning: true          # false: greedy on the loaded table (pure transfer)
    learning_rate: 0.1
    exploration_rate: 0.1
    exploration_decay: 1.0
    trial: 0
    save_path: ""           # saved here on the save_policy service and at shutdown
    # behaviour
    cmd_rate: 10.0          # [Hz] cmd_vel is republished this often (Pioneer drivers stop when it goes silent)
    perception_timeout: 0.5 # [s] no blobs for this long: zero velocity
    self_report_events: false   # true on a real robot: the FSA reports its own drops and fixes
