<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>hexa_bench</name>
  <version>0.1.0</version>
  <description>The Euler-versus-quaternion study of the seed paper, reproduced in numbers, and a ROS 2 node that records live runs.</description>
  <maintainer email="hexa-suite@example.com">Hexacopter suite developers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>hexa_dynamics</exec_depend>
  <exec_depend>hexa_control</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>hexa_common</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>tf2_msgs</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>trajectory_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <!-- rosbags (pure-Python rosbag2 reader), mcap (the bag writer and recovery), dask and distributed (Dask,
       the campaigns' engine) come from pip: see requirements.txt -->
  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
