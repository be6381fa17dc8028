<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>unicycle_tracking</name>
  <version>0.1.0</version>
  <description>
    Trajectory tracking for the kinematic unicycle with the spatial (right-invariant) group error
    on SE(2) (Hampsey, van Goor, Mahony), with body-fixed controllers for comparison: reference
    publisher, kinematic simulator, tracking controller, a path follower for Nav2 (follow_path),
    MCAP recorder and analysis tools.
  </description>
  <maintainer email="dev@unicycle-tracking.invalid">unicycle_tracking developers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>lifecycle_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>launch</exec_depend>
  <exec_depend>launch_ros</exec_depend>
  <exec_depend>tf2_ros_py</exec_depend>
  <exec_depend>nav2_msgs</exec_depend>
  <exec_depend>bondpy</exec_depend>
  <!-- the physics test bench's bases (core.sim.physics, imported only there) -->
  <exec_depend>python3-pybullet-pip</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-rosbags-pip</exec_depend>
  <!-- pip's mcap-ros2-support; it brings the mcap library (and zstandard) as its own
       dependencies, which have no rosdep keys of their own -->
  <exec_depend>mcap-ros2-support</exec_depend>

  <test_depend>ament_flake8</test_depend>
  <test_depend>ament_pep257</test_depend>
  <test_depend>python3-pytest</test_depend>
  <test_depend>bond</test_depend>
  <test_depend>tf2_msgs</test_depend>
  <test_depend>action_msgs</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
