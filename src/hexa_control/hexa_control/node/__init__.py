"""The controller node: a thin ROS adapter around the control core."""
