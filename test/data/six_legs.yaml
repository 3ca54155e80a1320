# A six-legged leg-wheel robot for the tests: the same gait code, three groups of two legs.
/**:
  ros__parameters:
    robot:
      leg_names: [fl, fr, ml, mr, hl, hr]
      leg_base_x: [0.80, 0.80, 0.0, 0.0, -0.80, -0.80]     # [m]
      leg_base_y: [0.20, -0.20, 0.30, -0.30, 0.20, -0.20]  # [m]
      leg_base_z: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]           # [m]
      leg_toward: [1, 1, 1, 1, -1, -1]
      link_lengths: [0.08, 0.30, 0.38]                     # [m]
      workspace_r_min: 0.30                                # [m]
      workspace_r_max: 0.60                                # [m]
      workspace_angle_min_deg: -20.0                       # [deg]
      workspace_angle_max_deg: 60.0                        # [deg]
      wheel_diameter: 0.60                                 # [m]
      tread: 0.58                                          # [m]
      mass: 90.0                                           # [kg]
      cog_x: 0.0                                           # [m]
      cog_y: 0.0                                           # [m]
gait:
  ros__parameters:
    gait_period: 0.03
    gait_type: free
    swing: {h_lift: 0.15, v_up: 0.5, v_r: 0.5, v_down: 0.5}
    t_cr: 0.06
    free:
      groups: ["fl fr", "ml mr", "hl hr"]
      restrict_always: false
    creep:
      groups: ["fl fr ml mr hl hr"]
      restrict_always: true
