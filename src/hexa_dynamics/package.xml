<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>hexa_dynamics</name>
  <version>0.1.0</version>
  <description>Newton-Euler dynamics of a hexacopter with quaternion and Euler-angle attitude, and the ROS 2 node that simulates it.</description>
  <maintainer email="hexa-suite@example.com">Hexacopter suite developers</maintainer>
  <license>Apache-2.0</license>

  <!-- setup.py compiles the physics kernels (hexa_dynamics_rk4) against Python's headers -->
  <build_depend>python3-dev</build_depend>

  <exec_depend>hexa_common</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>tf2_msgs</exec_depend>
  <test_depend>python3-pytest</test_depend>
  <test_depend>python3-hypothesis</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
