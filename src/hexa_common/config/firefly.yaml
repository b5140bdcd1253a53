# AscTec Firefly as modelled in RotorS (rotors_description/urdf/firefly.xacro), the
# default vehicle of the suite. One file serves every node that needs vehicle figures:
#   ros2 run hexa_dynamics dynamics_node --ros-args --params-file <this file>
# Units are SI; see hexa_common/core/vehicle.py for each field's meaning.
/**:
  ros__parameters:
    mass: 1.5                      # kg
    inertia: [0.0347563, 0.0458929, 0.0977]   # kg m^2, principal Ixx, Iyy, Izz (FRD)
    arm_length: 0.215              # m
    # rad from the nose, counter-clockwise seen from above: 30, 90, ..., 330 degrees
    rotor_angles: [0.5235987755982988, 1.5707963267948966, 2.6179938779914944, 3.6651914291880923, 4.71238898038469, 5.759586531581287]
    rotor_directions: [1, -1, 1, -1, 1, -1]   # +1 = counter-clockwise seen from above
    thrust_coefficient: 8.54858e-06  # N/(rad/s)^2
    moment_constant: 0.016         # m, yaw torque / thrust
    motor_time_constant: 0.025     # s
    max_rotor_speed: 838.0         # rad/s
    rotor_inertia: 1.6677e-05      # kg m^2 (5 g, 0.1 m rotor, as RotorS)
    gravity: 9.81                  # m/s^2
    linear_drag: 0.0               # N/(m/s)
    # Aerodynamics, felt only where the world models the air (a scenario's `wind:`); see vehicle.py
    body_drag: [0.0103, 0.0103, 0.0064]   # kg/m per body axis: 1/2 rho Cd A of RotorS's body box
    rotor_drag_coefficient: 8.06428e-05   # N/((rad/s)(m/s)), RotorS firefly.xacro
    rolling_moment_coefficient: 1.0e-06   # N m/((rad/s)(m/s)), RotorS firefly.xacro
    rate_damping: [0.0, 0.0, 0.0]         # N m s/rad per body axis
