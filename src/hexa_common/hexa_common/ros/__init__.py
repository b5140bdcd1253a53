"""The ROS node toolkit every node of the suite runs on."""
