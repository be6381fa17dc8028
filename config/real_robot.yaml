# A real differential-drive base (no simulator): the reference starts where the
# robot stands and waits there for the start service (ros2 service call
# /start std_srvs/srv/Trigger), holds while the robot lags or its odometry is lost,
# the controller speaks TwistStamped (Jazzy diff_drive_controller), never backs up,
# releases cmd_vel after five zeros when the reference is gone, with speed limits
# and timeouts on. Remap odometry and command to the base's
# topics on the command line (or use launch/tracking.launch.py real_robot:=true):
#
#   ros2 run unicycle_tracking reference_publisher --ros-args --params-file real_robot.yaml \
#       -r odom:=/diff_drive_controller/odom
#   ros2 run unicycle_tracking tracking_controller --ros-args --params-file real_robot.yaml \
#       -r odom:=/diff_drive_controller/odom -r cmd_vel:=/diff_drive_controller/cmd_vel
#
# A small ellipse at walking pace: |v| <= 0.44 m/s, |Omega| <= 0.5 rad/s nominally.
/**:
  ros__parameters:
    use_sim_time: false
    controller: spatial

reference_publisher:
  ros__parameters:
    trajectory: ellipse
    semi_axes: [1.0, 1.5]
    angular_frequency: 0.3  # one lap in about 21 s
    rate_hz: 50.0
    start_at_robot: true
    wait_for_start: true  # stands until the start service
    max_lag: 0.5  # m: further behind, the reference holds for the robot

tracking_controller:
  ros__parameters:
    stamped_cmd_vel: true
    odom_frame_id: odom
    base_frame_id: base_link
    max_linear_speed: 0.6  # m/s
    max_angular_speed: 1.5  # rad/s
    max_linear_acceleration: 1.0  # m/s^2; NaN (.nan) = none
    max_linear_deceleration: 2.0  # m/s^2
    max_angular_acceleration: 4.0  # rad/s^2
    allow_reversing: false
    idle_zeros: 5  # then silence: teleop or a mux may command the base
    # A real base turns and drives by other amounts than commanded, and late. The one
    # line to switch on (docs/robustness.md): compensate_mismatch: true. It estimates
    # the base's turning and speed scale, removes the rest by integral action, and acts
    # on the pose predicted base_delay ahead (latency + lag time constant, from the
    # odometry stamp; 0.05 s suits a diff_drive_controller base, and 0 to 0.2 s all
    # track within a centimetre on the package's model of a typical base).
    compensate_mismatch: false
    base_delay: 0.05  # s
    odom_timeout: 0.25  # s
    reference_timeout: 0.25  # s
