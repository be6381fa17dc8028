# The paper's Section 6.2 run with the ellipse centred at (3, 3), in lockstep
# simulated time: p(0) = p_d(0) + (3, -2), theta(0) = theta_d(0) + pi/2.
# The controller and the duration are kept under /** so that a -p after the file
# overrides them:  tracking_controller --ros-args --params-file THIS -p controller:=kanayama
# (ROS 2 stores -p values under /**, and a node-specific entry would win over them).
/**:
  ros__parameters:
    use_sim_time: true
    controller: spatial
    duration: 30.0  # simulated seconds, then the simulator exits

reference_publisher:
  ros__parameters:
    trajectory: ellipse
    semi_axes: [3.0, 5.0]
    angular_frequency: 1.2566370614359172  # 2 pi / 5
    origin: [3.0, 3.0]
    rate_hz: 100.0
    start_time: 0.0  # t = 0 at simulated time 0

unicycle_simulator:
  ros__parameters:
    use_sim_time: false  # the simulator is the clock
    initial_pose: [9.0, 1.0, 3.141592653589793]  # p_d(0) = (6.0, 3.0), theta_d(0) = pi/2
    rate_hz: 100.0
    publish_clock: true
    lockstep: true
    stamped_cmd_vel: true

tracking_controller:
  ros__parameters:
    error_origin_mode: fixed  # the paper's Section 6: E in the odometry frame, origin (0, 0)
    error_origin: [0.0, 0.0]
    feedforward: continuous
    stamped_cmd_vel: true
    wait_for_reference: true
