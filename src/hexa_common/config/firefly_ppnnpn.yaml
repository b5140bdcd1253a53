# The Firefly of firefly.yaml with the PPNNPN spin layout of Du, Quan, Yang and Cai (arXiv
# 1403.5986): rotors 1, 2 and 5 counter-clockwise, 3, 4 and 6 clockwise seen from above, with
# rotors numbered counter-clockwise from the front left (30 degrees) as in firefly.yaml. Everything
# else is firefly.yaml's; hexa_bench.study.authority.LAYOUTS holds the same spins.
/**:
  ros__parameters:
    mass: 1.5                      # kg
    inertia: [0.0347563, 0.0458929, 0.0977]   # kg m^2, principal Ixx, Iyy, Izz (FRD)
    arm_length: 0.215              # m
    # rad from the nose, counter-clockwise seen from above: 30, 90, ..., 330 degrees
    rotor_angles: [0.5235987755982988, 1.5707963267948966, 2.6179938779914944, 3.6651914291880923, 4.71238898038469, 5.759586531581287]
    rotor_directions: [1, 1, -1, -1, 1, -1]   # +1 = counter-clockwise seen from above: PPNNPN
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
