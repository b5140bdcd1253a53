"""The ROS toolkit every node of the suite shares: main(), executor, parameters, QoS, message conversions."""
