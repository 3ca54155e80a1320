# Chariot 3 (Nakajima, Nakano, Takahashi 2008, Table 1) as ROS 2 parameters.
#
# One file for every node: the `/**` section is the robot geometry shared by the gait node,
# the sim node and the hardware bridge (never duplicated per node); `gait:` holds the gait
# algorithm's settings.  The ROS-free library reads the same file
# (chariot_gait.config.load_config), so the kinematic scenario runner and the nodes can never
# disagree about the robot.
#
# Frames (REP 103): base_link, x forward, y left, z up, origin at the wheel-axle midpoint.
# Per-leg values are lists in the order of robot.leg_names.
/**:
  ros__parameters:
    robot:
      leg_names: [fl, fr, hl, hr]
      leg_base_x: [0.46, 0.46, -0.46, -0.46]     # [m] yaw-joint axis, 0.92 m front-back
      leg_base_y: [0.20, -0.20, 0.20, -0.20]     # [m] 0.40 m left-right; sign = side
      leg_base_z: [0.0, 0.0, 0.0, 0.0]           # [m] hip height above the wheel axle
      # +1: workspace angle grows toward +x (front legs); -1: toward -x (hind legs)
      leg_toward: [1, 1, -1, -1]
      link_lengths: [0.08, 0.30, 0.38]           # [m] 1st (yaw), 2nd, 3rd (pitch) links
      workspace_r_min: 0.30                      # [m] annular sector, about the yaw axis
      workspace_r_max: 0.60                      # [m]
      workspace_angle_min_deg: -20.0             # [deg] from lateral-outward, see leg_toward
      workspace_angle_max_deg: 60.0              # [deg]
      wheel_diameter: 0.60                       # [m]
      tread: 0.58                                # [m] distance between the wheel contacts
      mass: 65.0                                 # [kg]
      cog_x: 0.0                                 # [m] centre of gravity in base_link
      cog_y: 0.0                                 # [m]

gait:
  ros__parameters:
    gait_period: 0.03            # [s] the paper's 30 ms gait cycle
    gait_type: free              # free (two-leg-returning) | creep (baseline of ref. [4])
    swing:
      h_lift: 0.15               # [m] lift height of the rectangular swing
      v_up: 0.5                  # [m/s] lifting speed
      v_r: 0.5                   # [m/s] horizontal return speed
      v_down: 0.5                # [m/s] placing speed
    # T_cr: time margin of Eqs. 5 and 8 (the paper gives none).  Must be >= one gait period
    # or support feet can pass their limit between two cycles (READING.md, open points).
    t_cr: 0.06                   # [s]
    # Groups: each string is one group of leg names, at most one of which swings at a time.
    free:
      groups: ["fl fr", "hl hr"]
      restrict_always: false     # restrict only groups with a swinging leg (Sec. 2.3)
    creep:
      groups: ["fl fr hl hr"]
      restrict_always: true      # ref. [4]: support legs restrict even when all support
      halt_remedy: none          # the baseline runs the paper's rules (see halt_remedy below)
    # Speed at which the lift rule (Eqs. 6-7) is evaluated:
    #   max_previous_allowed: the larger of the previous cycle's restricted speed and the
    #                         speed allowed before any new lift (default; never stalls creep)
    #   restricted:           the speed allowed before any new lift only
    #   command:              the unrestricted command
    lift_rule_speed: max_previous_allowed
    # Keep every supporting foot inside its workspace within the next cycle by slowing the
    # body (covers a placing leg, which Eq. 9 does not).  false runs the paper's rules alone.
    workspace_guard: true
    # Remedy for halts the paper's rules allow (see docs/free-gait.md, "Halts"):
    #   none:        the paper's rules alone
    #   land_early:  a horizontally moving swing leg whose group holds the robot below
    #                halt_speed_ratio of the command places at once where it is, provided
    #                that point has land_early_stroke of path ahead, so its partner can lift
    halt_remedy: land_early
    halt_speed_ratio: 0.05       # [-] fraction of the command
    land_early_stroke: 0.10      # [m]
    # ---- gait node (chariot_ros/gait_node.py) ---- owned by the node; keep this block last.
    cmd_vel_timeout: 0.5         # [s] no fresh valid cmd_vel this long: ramp to zero (> 0)
    cmd_vel_stamped: false       # true: cmd_vel is geometry_msgs/TwistStamped, else Twist
    max_linear_speed: 1.0        # [m/s] |linear.x| clamp
    max_angular_speed: 1.0       # [rad/s] |angular.z| clamp
    timeout_ramp_time: 0.5       # [s] ramp from the last command to zero after the timeout
    diagnostics_period: 1.0      # [s] /diagnostics summary period
    publish_markers: true        # foot_markers (MarkerArray) for RViz
    markers_period: 0.2          # [s] foot_markers period (RViz needs a few Hz)
    # ---- end of the gait node block

# ---- sim node (chariot_ros/sim_node.py, PyBullet); also read by `--engine pybullet`.
sim:
  ros__parameters:
    physics_dt: 0.001            # [s] physics step
    gui: false                   # true: PyBullet GUI window (needs a display); default DIRECT
    real_time_factor: 1.0        # [-] 1.0 = wall clock; larger runs faster (use_sim_time)
    terrain: flat                # flat | rough (heightfield with bumps of rough_height)
    terrain_seed: 0              # seed of the rough terrain
    rough_height: 0.03           # [m] highest bump of the rough terrain
    friction: 1.0                # [-] feet, wheels and ground
    wheel_torque: 200.0          # [N m] wheel motor torque limit (velocity control)
    landing_speed: 0.5           # [m/s] lowering speed of a foot searching for contact
    landing_max_depth: 0.08      # [m] deepest search below the target
    target_timeout: 0.5          # [s] no foot_targets / cmd_vel_limited: hold legs, stop wheels
    publish_period: 0.01         # [s] of sim time between joint_states / odom / clock
    diagnostics_period: 1.0      # [s] of sim time between /diagnostics

# ---- hardware bridge (chariot_ros/bridge_node.py, chariot-hil); see docs/hardware.md.
# Per-joint-kind lists: [yaw, hip, knee, wheel].  Frame IDs: config/chariot3_can.dbc + board ID.
hw_bridge:
  ros__parameters:
    can_interface: socketcan     # python-can interface: socketcan on the robot, virtual in tests
    can_channel: can0
    can_bitrate: 1000000         # [bit/s] set on the interface (ip link); for the load figure
    dbc_file: ''                 # '' = the installed config/chariot3_can.dbc
    autostart: false             # configure + activate at start-up (chariot-hil: true)
    control_period: 0.005        # [s] control loop (own thread, absolute deadlines)
    sched_priority: 80           # SCHED_FIFO priority of the control thread (0: do not ask)
    board_names: [fl, fr, hl, hr, wheels]   # one board per leg, one for the two wheels
    board_ids: [1, 2, 3, 4, 5]
    board_timeout: 0.02          # [s] firmware: zero torque without valid commands this long
    heartbeat_period: 0.1        # [s] firmware: board heartbeat period
    configure_timeout: 0.5       # [s] configure fails unless every board's heartbeat arrives
    torque_lsb: 0.001            # [N m] motor torque per command count (int16, saturated)
    encoder_cpr: [4096.0, 4096.0, 4096.0, 4096.0]   # [counts/rev] motor encoders
    gear_ratio: [50.0, 100.0, 100.0, 30.0]          # [-] motor to joint
    tau_max: [150.0, 300.0, 300.0, 200.0]           # [N m] joint torque limits
    # Gains for the 5 ms cycle with one-cycle-old feedback (docs/hardware.md, "Gains"): the
    # sim's 1 kHz gains (kp 800/2500/2500, kd 20/40/30) whip the legs at this period.
    kp: [200.0, 300.0, 200.0]    # [N m/rad] leg PD: yaw, hip, knee (same law as the sim)
    kd: [4.0, 4.0, 2.0]          # [N m s/rad] leg PD: yaw, hip, knee
    damping: [8.0, 8.0, 4.0, 10.0]   # [N m s/rad] safe state: tau = -damping * qd
    wheel_kp: 20.0               # [N m s/rad] wheel velocity loop
    foot_radius: 0.025           # [m] foot sphere (the IK reaches its centre)
    target_timeout: 0.2          # [s] foot targets older: latched damping (ERROR)
    feedback_timeout_cycles: 3   # cycles without feedback: board lost (ERROR)
    max_joint_speed: 20.0        # [rad/s] faster encoder changes are jumps (ERROR)
    # Bounded motion (chariot_model/motion_limits.py, shared with the sim) and the safe state
    # (chariot_hw/safe_state.py); docs/hardware.md, "Faults and the safe state".
    joint_speed_limit: [10.0, 10.0, 10.0]      # [rad/s] leg joint references (walking: 8.4 peak)
    joint_accel_limit: [2000.0, 2000.0, 2000.0]   # [rad/s^2] leg joint reference acceleration
    max_foot_speed: 3.0          # [m/s] faster foot-target velocity: target rejected
    target_reject_distance: 0.05 # [m] further from the reachable set: rejected, else clamped
    hold_kp: [200.0, 300.0, 200.0]   # [N m/rad] safe-state posture hold (5 ms-safe gains)
    hold_kd: [4.0, 4.0, 2.0]     # [N m s/rad] safe-state posture hold
    hold_time: 1.0               # [s] hold the measured posture, then lower the lifted feet
    lowering_speed: 0.05         # [m/s] foot speed lowering to the rest pose (wheels braked)
    torque_ramp_time: 0.2        # [s] torques cross-fade this long after a hold, reset, activate
    send_error_limit: 3          # consecutive failed sends: safe state (ERROR)
    publish_period: 0.01         # [s] joint_states / odom
    diagnostics_period: 1.0      # [s] /diagnostics
