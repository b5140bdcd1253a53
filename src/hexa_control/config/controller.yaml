# Gains and limits of hexa_controller (hexa_control/controller.py documents each).
# Load it after the vehicle file, which gives the vehicle figures:
#   controller_node --ros-args --params-file firefly.yaml --params-file controller.yaml
/**:
  ros__parameters:
    position_kp: 1.6
    position_ki: 0.3
    max_speed: 3.0
    velocity_kp: 4.5
    altitude_kp: 2.0
    altitude_ki: 1.0
    max_climb_rate: 2.0
    climb_kp: 6.0
    integral_zone: 0.15
    max_tilt: 0.6
    max_vertical_acceleration: 6.0
    attitude_kp: 8.0
    yaw_kp: 3.0
    yaw_acceleration: 1.8
    max_rate: 10.0
    max_yaw_rate: 2.0
    rate_kp: 25.0
    rate_ki: 10.0
    rate_kd: 0.2
    yaw_rate_kp: 6.0
    yaw_rate_ki: 2.0
    max_angular_acceleration: 80.0
    max_yaw_acceleration: 10.0
    ground_tolerance: 0.02
