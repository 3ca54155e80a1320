# teleop_twist_joy for Chariot (launch/*.launch.py with joystick:=true).  Publishes
# geometry_msgs/Twist on cmd_vel (publish_stamped_twist false, the gait node's default).
# Hold the enable button (LB on an Xbox-style pad) and use the left stick; the turbo button
# (RB) gives the larger scales.  Speeds stay below the gait node's max_linear_speed /
# max_angular_speed.  `/**` so that it applies under any namespace (only this node reads it).
/**:
  ros__parameters:
    require_enable_button: true
    enable_button: 4               # LB
    enable_turbo_button: 5         # RB
    axis_linear:
      x: 1                         # left stick up/down
    scale_linear:
      x: 0.15                      # [m/s]
    scale_linear_turbo:
      x: 0.30                      # [m/s]
    axis_angular:
      yaw: 0                       # left stick left/right
    scale_angular:
      yaw: 0.3                     # [rad/s]
    scale_angular_turbo:
      yaw: 0.6                     # [rad/s]
    publish_stamped_twist: false
