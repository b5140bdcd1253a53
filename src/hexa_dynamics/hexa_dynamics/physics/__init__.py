"""The physics core: vehicle figures, attitude maths, the models, the world. Pure Python + numpy/scipy, no rclpy."""
