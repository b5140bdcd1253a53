"""The dynamics node: a thin ROS adapter around the physics world."""
