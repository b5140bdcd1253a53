"""The control core: PID, allocation, the cascaded controller. Pure Python + numpy, no rclpy."""
