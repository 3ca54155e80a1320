# Chariot 3 (Nakajima, Nakano, Takahashi 2008, Table 1) as ROS 2 parameters.
#
# One file for every node: the `/**` section is the robot geometry shared by the gait node,
# the sim node and the hardware bridge (never duplicated per node); `/**/gait` holds the gait
# algorithm's settings.  Node sections are keyed `/**/<node>` so that they apply under any
# namespace (`--ros-args -r __ns:=/r1 --params-file <this file>`).  The ROS-free library
# reads the same file (chariot_gait.config.load_config), so the kinematic scenario runner and
# the nodes can never disagree about the robot.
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
      # [N m] joint torque limits and [rad/s] joint speed limits: yaw, hip, knee, wheel
      joint_torque_max: [150.0, 300.0, 300.0, 200.0]
      joint_speed_max: [10.0, 10.0, 10.0, 20.0]
      # Bounded motion of a leg, the same in the sim and on the robot (chariot_model/
      # motion_limits.py): joint reference acceleration, foot-target speed, and how far a
      # target may lie from what the leg can reach (rejected beyond, clamped nearer, used as
      # it is within the tolerance)
      joint_accel_max: [2000.0, 2000.0, 2000.0]  # [rad/s^2] yaw, hip, knee
      foot_speed_max: 3.0                        # [m/s]
      target_reject_distance: 0.05               # [m]
      target_clamp_tolerance: 0.02               # [m]
      foot_radius: 0.025                         # [m] contact sphere of each foot; foot targets
                                                 # are its bottom, the IK reaches its centre
      imu_offset: [0.0, 0.0, 0.0]                # [m] imu_link in base_link (the body centre)
    # Wheel mode (docs/wheel-mode.md): the balance law (chariot_model/balance.py, a discrete
    # LQR from the URDF's masses at the tucked pose) and the mode machine and kickstand
    # (chariot_model/modes.py); the same for the sim, the bridge and the gait node.
    wheel_mode:
      control_period: 0.005      # [s] period of the balance law (the bridge's 5 ms cycle)
      q_balance: [2000.0, 10.0, 5.0, 40.0]   # LQR weights: pitch, pitch rate, position, speed
      r_balance: 0.02            # LQR weight of the summed wheel torque
      q_yaw: [5.0, 20.0]         # LQR weights: heading error, yaw-rate error
      r_yaw: 0.01                # LQR weight of the differential wheel torque
      accel_max: 1.0             # [m/s^2] reference acceleration bound (lean, torque may lower it)
      yaw_accel_max: 4.0         # [rad/s^2] reference yaw acceleration bound
      jerk_max: 2.0              # [m/s^3] reference acceleration rate bound
      stop_jerk: 1.5             # [m/s^3] jerk bound of the stop to rest (slow; <= jerk_max)
      speed_time_constant: 0.5   # [s] the reference speed approaches the command
      lean_max_deg: 4.0          # [deg] largest steady lean of the acceleration feed-forward
      speed_max: 2.5             # [m/s] largest reference speed
      yaw_rate_max: 2.5          # [rad/s] largest reference yaw rate
      torque_headroom: 0.6       # [-] of the wheel torque limit for the feed-forward
      speed_headroom: 0.8        # [-] of the wheel speed limit for the reference
      trim_gain: 0.3             # [1/s] balance-pitch trim rate (0: off)
      trim_max_deg: 20.0         # [deg] balance-pitch trim bound
      position_error_max: 0.5    # [m] position-error state bound (anti-windup)
      counterweight_max: 0.042   # [m] CoM shift the tucked legs may give accelerating (0: off)
      counterweight_speed: 3.0   # [rad/s] hip rate of the counterweight legs
      replan_speed_error: 0.15   # [m/s] speed this far off the reference (a push): it restarts (0: off)
      tuck_hip: -1.4             # [rad] tucked pose: thigh up (each leg keeps its stance yaw)
      tuck_knee: 0.3             # [rad] tucked pose: shank relative to the thigh
      tuck_tolerance: 0.03       # [rad] every leg joint this near the tuck: tucked
      unload_speed: 0.5          # [rad/s] leg joint rate while unloading
      lift_speed: 3.0            # [rad/s] leg joint rate lifting to the tuck
      lower_speed: 3.0           # [rad/s] leg joint rate lowering to the stance
      kickstand_speed: 8.0       # [rad/s] leg joint rate of the kickstand
      lower_depth: 0.03          # [m] lowering aims this far below the ground, stops at contact
      settle_time: 0.1           # [s] every foot down this long before unloading
      settle_press: 0.03         # [m] settle: a support foot not touching goes down, at most this
      settle_press_speed: 0.05   # [m/s] settle: how fast such a foot goes down
      settle_grace: 1.0          # [s] settle with no swing this long: unload (a foot out of reach)
      unload_time: 0.3           # [s] unloading before the lift
      share_time: 0.2            # [s] feet down, wheels in their velocity loop, then the gait
      stop_speed: 0.05           # [m/s] slowing ends below this speed
      switch_speed_max: 2.5      # [m/s] requests while faster are refused (too fast)
      transition_timeout: 5.0    # [s] settle / lift / lower longer: give up / kickstand
      pitch_limit_deg: 12.0      # [deg] kickstand: pitch this far from the balance pitch
      saturation_time: 0.3       # [s] kickstand: wheel torque saturated this long
      imu_timeout: 0.05          # [s] kickstand: no IMU sample this long
      command_timeout: 0.5       # [s] kickstand: no command this long

/**/gait:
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
    # Velocity-aware free gait (docs/free-gait.md, "Velocity-aware rule"): the paper's groups,
    # swing, t_cr and restriction, with the landing point of Eqs. VA-1, VA-2.
    free_va:
      groups: ["fl fr", "hl hr"]
      restrict_always: false
      lift_rule: velocity_aware  # paper (Eqs. 3-7, centre landing) | velocity_aware
      landing_candidates: 9      # [-] candidate grid per axis (radii x angles) of Eq. VA-2
      landing_inset: 0.02        # [m] candidates of (VA-2) this far inside the border
      landing_shift: 0.005       # [m] land this far past Q (a direction anywhere in the bin enters)
      direction_bin_deg: 1.0     # [deg] resolution of the landing table over atan2(omega, v)
      landing_spread_deg: 0.0    # [deg] (VA-3) the landing must also hold if the command turns
      landing_min_gain: 0.005    # [-] (VA-2) only where its k beats the centre landing's by this
      steady_tolerance_deg: 3.0  # [deg] (VA-4) band of atan2(omega, v) a steady command stays in
      steady_time: 1.0           # [s] (VA-4) steady this long: land by (VA-2), else at the centre
      margin_slack: 0.003        # [m] (VA-5) landing paths this much nearer the edge than the centre's
      land_early_gain: 0.25      # [-] (VA-6) place early when the group's speed bound rises this much
      land_early_pairing: same_side  # (VA-7) place early only into a same-side swinging pair | any
      # Swing path: rectangular (Eq. 3: lift, move at v_r, place) | blended (moves toward x_d
      # once the foot clears blend_clearance and places while still moving; never faster than
      # max(v_up, v_r, v_down), h_lift held over the middle of the path; docs/free-gait.md).
      swing_path: blended
      blend_clearance: 0.03      # [m] height cleared before moving toward x_d (< swing.h_lift)
      blend_run: 0.25            # [m] horizontal run of each ramp between blend_clearance and h_lift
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
    # Wheel mode (~/wheel_mode, locomotion_mode; the machine's settings: /** wheel_mode)
    mode_button: -1              # joy button toggling wheel / leg-wheel on its press (-1: off)
    mode_state_timeout: 0.5      # [s] no locomotion_state from the robot: requests refused
    base_frame_id: base_link     # frame of foot_targets, cmd_vel_limited, foot_markers
    tf_prefix: ''                # put before every frame ID (e.g. r1/, as on the robot side)
    # ---- end of the gait node block

# ---- sim node (chariot_ros/sim_node.py, PyBullet); also read by `--engine pybullet`.
/**/sim:
  ros__parameters:
    physics_dt: 0.001            # [s] physics step
    gui: false                   # true: PyBullet GUI window (needs a display); default DIRECT
    real_time_factor: 1.0        # [-] 1.0 = wall clock; larger runs faster (use_sim_time)
    terrain: flat                # flat | rough (heightfield with bumps of rough_height)
    terrain_seed: 0              # seed of the rough terrain
    rough_height: 0.03           # [m] highest bump of the rough terrain
    rough_cell: 0.2              # [m] collision heightfield cell, snapped to a whole fraction of
                                 # the bump spacing (every bump a vertex: same relief, ~2x
                                 # cheaper contacts than 0.1)
    solver_iterations: 20        # PyBullet numSolverIterations (its default 50; walking results
                                 # the same, bench/bench_sim.py)
    rough_bump: 0.4              # [m] spacing of the random bump heights
    rough_size: 16.0             # [m] side of the rough square, centred on the start
    friction: 1.0                # [-] feet, wheels and ground
    wheel_mode_physics: false    # true: round wheels, no PyBullet default damping (wheel mode,
                                 # docs/wheel-mode.md); chariot-scenario sets it for modes
    # The sim's leg PD for its 1 kHz loop (the bridge has its own for 5 ms): yaw, hip, knee
    kp: [800.0, 2500.0, 2500.0]  # [N m/rad]
    kd: [20.0, 40.0, 30.0]       # [N m s/rad]
    tuck_kd: [10.0, 15.0, 10.0]  # [N m s/rad] leg damping in joint space (wheel mode's tuck,
                                 # lowering, kickstand): the kd above chatter with legs up
    landing_speed: 0.5           # [m/s] lowering speed of a foot searching for contact
    landing_max_depth: 0.08      # [m] deepest search below the target
    landing_preload: 0.005       # [m] a landed foot is held this far below its touchdown
    reference_period: 0.005      # [s] a leg's joint references (landing, IK, tracker) updated
                                 # this often while it follows its target at the target's rate;
                                 # between, they move on at that rate (0.001: every step)
    target_timeout: 0.5          # [s] no foot_targets / cmd_vel_limited: hold legs, stop wheels
    publish_period: 0.01         # [s] of sim time between joint_states / odom / clock
    diagnostics_period: 1.0      # [s] of sim time between /diagnostics
    # The simulated IMU (imu/data, sensor_msgs/Imu in imu_link; chariot_model/imu.py): a Bosch
    # BMI088 (datasheet: gyro 0.014 deg/s/sqrt(Hz), accel 175 ug/sqrt(Hz), zero-g offset 20 mg)
    # behind an attitude filter; also run by chariot-hil.
    imu:
      rate_hz: 400.0             # [Hz] on the sim clock (>= 200; at most one per physics step)
      latency: 0.002             # [s] published this long after the measurement (its stamp)
      gyro_noise_density: 0.000244   # [rad/s/sqrt(Hz)] white noise (std x sqrt(rate_hz))
      accel_noise_density: 0.00172   # [m/s^2/sqrt(Hz)]
      gyro_bias_stddev: 0.00175  # [rad/s] constant bias per axis, drawn at start (0.1 deg/s)
      gyro_bias_walk: 0.0001     # [rad/s^2/sqrt(Hz)] bias random walk
      accel_bias_stddev: 0.196   # [m/s^2] constant bias per axis, drawn at start (20 mg)
      accel_bias_walk: 0.0004    # [m/s^3/sqrt(Hz)] bias random walk
      orientation_noise: 0.00175 # [rad] white, per axis (the attitude filter's; 0.1 deg)
      seed: 0                    # seed of the noise and the biases
    # Frames (REP 105), as on hw_bridge: odom -> base_link on /tf with the stamp of odom.
    odom_frame_id: odom
    base_frame_id: base_link
    tf_prefix: ''                # e.g. r1/ (as robot_state_publisher's frame_prefix)
    enable_odom_tf: true         # false: odom topic only (as diff_drive_controller)
    # odom's covariance diagonals (x, y, z, roll, pitch, yaw), as diff_drive_controller's
    pose_covariance_diagonal: [0.001, 0.001, 0.001, 0.001, 0.001, 0.01]
    twist_covariance_diagonal: [0.001, 0.001, 0.001, 0.001, 0.001, 0.01]

# ---- hardware bridge (chariot_ros/bridge_node.py, chariot-hil); see docs/hardware.md.
# Per-joint-kind lists: [yaw, hip, knee, wheel].  Frame IDs: config/chariot3_can.dbc + board ID.
/**/hw_bridge:
  ros__parameters:
    can_interface: socketcan     # python-can interface: socketcan on the robot, virtual in tests
    can_channel: can0
    can_bitrate: 1000000         # [bit/s] set on the interface (ip link); for the load figure
    dbc_file: ''                 # '' = the installed config/chariot3_can.dbc
    autostart: false             # configure + activate at start-up (chariot-hil: true)
    control_period: 0.005        # [s] control loop (own thread, absolute deadlines)
    sched_priority: 80           # SCHED_FIFO priority of the control thread (0: do not ask)
    loop_process: true           # control loop in a process of its own (false: node thread)
    board_names: [fl, fr, hl, hr, wheels]   # one board per leg, one for the two wheels
    board_ids: [1, 2, 3, 4, 5]
    board_timeout: 0.02          # [s] firmware: zero torque without valid commands this long
    heartbeat_period: 0.1        # [s] firmware: board heartbeat period
    configure_timeout: 0.5       # [s] configure fails unless every board's heartbeat arrives
    torque_lsb: 0.001            # [N m] motor torque per command count (int16, saturated)
    encoder_cpr: [4096.0, 4096.0, 4096.0, 4096.0]   # [counts/rev] motor encoders
    gear_ratio: [50.0, 100.0, 100.0, 30.0]          # [-] motor to joint
    # joint torque limits: robot.joint_torque_max (shared with the sim)
    # Gains for the 5 ms cycle with one-cycle-old feedback (docs/hardware.md, "Gains"): the
    # sim's 1 kHz gains (kp 800/2500/2500, kd 20/40/30) whip the legs at this period.
    kp: [200.0, 300.0, 200.0]    # [N m/rad] leg PD: yaw, hip, knee (same law as the sim)
    kd: [4.0, 4.0, 2.0]          # [N m s/rad] leg PD: yaw, hip, knee
    # wheel mode's legs in joint space (tuck, lowering, kickstand): a tucked leg's small
    # inertia makes the walking kp oscillate in the 5 ms loop; with the one-cycle-old feedback
    # a knee kp of 100 made the tucked leg's 13 Hz hip-knee mode unstable (the knees rang up
    # to 65 % of their speed limit balancing, beyond it braking); the hip's kd damps its
    # 2.3 Hz mode, a knee kd above 1 destabilises the 13 Hz one (docs/wheel-mode.md)
    tuck_kp: [100.0, 150.0, 60.0]    # [N m/rad] yaw, hip, knee
    tuck_kd: [2.0, 4.0, 1.0]     # [N m s/rad] yaw, hip, knee
    # and the fastest joint reference they follow within robot.joint_speed_max (wheel_mode's
    # faster speeds, the kickstand's 8 rad/s, are cut to it: 8 whipped the knees to 35 rad/s)
    tuck_speed_max: 3.5          # [rad/s]
    # their acceleration bound when not landing on contact (unload, lift, counterweight): the
    # tuck's reference stopping at once set the knees ringing beyond their speed limit
    tuck_accel_max: 60.0         # [rad/s^2]
    # and that of the tuck itself (unload, lift; at most tuck_accel_max): from a walked stance
    # (the legs moving unlike) 60 set the tucked legs and the body on its wheels ringing at
    # 2.3 Hz beyond tuck_tolerance (1.6 s hand-stepped, up to transition_timeout on
    # chariot-hil); 5 spreads the legs' start and stop over about one period of that ringing
    lift_accel_max: 5.0          # [rad/s^2]
    damping: [8.0, 8.0, 4.0, 10.0]   # [N m s/rad] damping safe state: tau = -damping * qd
    wheel_kp: 20.0               # [N m s/rad] wheel velocity loop
    target_timeout: 0.2          # [s] foot targets older: latched posture hold (ERROR)
    clamp_timeout: 0.5           # [s] targets clamped this long: rejected (then stale: hold)
    feedback_timeout_cycles: 3   # cycles without feedback: board lost (ERROR)
    max_joint_speed: 20.0        # [rad/s] faster encoder changes are jumps (ERROR)
    # Bounded motion: robot.joint_speed_max, joint_accel_max, foot_speed_max and
    # target_reject_distance (shared with the sim).  The safe state (chariot_hw/safe_state.py;
    # docs/hardware.md, "Faults and the safe state"):
    hold_kp: [200.0, 300.0, 200.0]   # [N m/rad] safe-state posture hold (5 ms-safe gains)
    hold_kd: [4.0, 4.0, 2.0]     # [N m s/rad] safe-state posture hold
    hold_time: 1.0               # [s] hold the measured posture, then lower the lifted feet
    lowering_speed: 0.05         # [m/s] foot speed lowering to the rest pose (wheels braked)
    torque_ramp_time: 0.2        # [s] torques cross-fade this long after a hold, reset, activate
    # Joint speed governor (chariot_model/motion_limits.py, govern_speed): from onset x
    # robot.joint_speed_max on, the torque in the direction of motion is at most
    # gain x (limit - speed), the speed extrapolated lookahead ahead (docs/hardware.md)
    speed_governor_onset: 0.4    # [-] fraction of the joint speed limit
    speed_governor_gain: 5.0     # [N m s/rad] torque ceiling slope (braking beyond the limit)
    speed_governor_lookahead: 0.0125   # [s] feedback age + the cycle the torque acts
    recovery_speed: 0.4          # [-] x joint_speed_max after activate / reset, until on target
    recovery_governor_speed: 0.7   # [-] x joint_speed_max: the governor's limit meanwhile
    # One bad board is one bad leg (docs/hardware.md, "Board isolation"): a fault confined to
    # one board isolates it, the healthy legs hold (false: the whole robot's safe state).
    isolate_boards: true
    frozen_cycles: 3             # same feedback frame (counts + counter echo) while enabled
    drop_window_cycles: 40       # [cycles] window of the missing / malformed feedback fraction
    drop_limit: 0.2              # [-] beyond it the board is isolated
    rejoin_cycles: 40            # [cycles] healthy feedback before ~/reset takes a board back
    board_watchdog_mode: hold    # the boards' own watchdog: zero_torque | damping | hold
    send_error_limit: 3          # consecutive failed sends: safe state (ERROR)
    publish_period: 0.01         # [s] joint_states / odom
    diagnostics_period: 1.0      # [s] /diagnostics
    imu_timeout: 0.05            # [s] no valid imu/data this long: stale (leg-wheel: reported)
    # wheel mode, lowering: no foot switches, a foot touched when its hip or knee lags its
    # reference by more than this while (nearly) still
    touch_error: 0.08            # [rad]
    # wheel mode, kickstand without the IMU or the command (docs/wheel-mode.md): the wheels'
    # velocity loop rolls out from the speed at the fault, this slowly until a leg landed,
    # then this (a hard stop pitches the body onto legs still coming down)
    kickstand_roll_decel: 1.0    # [m/s^2]
    kickstand_decel: 2.0         # [m/s^2]
    # wheel mode, while the wheels carry the pitch (lift to the kickstand): what the wheel
    # board's own watchdog does, damping with this (BOARD_CFG, sent as the phases change)
    # instead of board_watchdog_mode's brake (hold: wheel_kp, full torque at speed: a silent
    # wheel board at 1.5 m/s pitched the body 19.5 deg onto legs still coming down)
    wheel_mode_watchdog_damping: 4.0   # [N m s/rad]
    # Frames (REP 105), as on the sim node: odom -> base_link on /tf with the stamp of odom.
    odom_frame_id: odom
    base_frame_id: base_link
    tf_prefix: ''                # e.g. r1/ (as robot_state_publisher's frame_prefix)
    enable_odom_tf: true         # false: odom topic only (as diff_drive_controller)
    # odom's covariance diagonals (x, y, z, roll, pitch, yaw), as diff_drive_controller's
    pose_covariance_diagonal: [0.001, 0.001, 0.001, 0.001, 0.001, 0.01]
    twist_covariance_diagonal: [0.001, 0.001, 0.001, 0.001, 0.001, 0.01]
