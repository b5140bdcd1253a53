"""Pure Python + numpy: what every package computes with; no ROS."""
