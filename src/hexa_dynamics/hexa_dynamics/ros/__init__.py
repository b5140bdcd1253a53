"""The dynamics node's own ROS side: its state messages, CDR transforms and the robot's frame tree on TF."""
