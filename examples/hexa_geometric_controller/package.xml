<?xml version="1.0"?>
<package format="3">
  <name>hexa_geometric_controller</name>
  <version>0.1.0</version>
  <description>An example controller flown in the hexacopter suite through its topics only: the geometric SE(3) tracking controller of Lee, Leok and McClamroch, with RotorS's gains for the Firefly.</description>
  <maintainer email="hexa@example.com">hexa suite developers</maintainer>
  <license>Apache-2.0</license>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
