"""The vehicle as ROS tools draw it: its frames and its robot model (URDF), pure Python."""
