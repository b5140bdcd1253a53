# RotorS's gains for the Firefly (rotors_gazebo/resource/lee_controller_firefly.yaml), in the
# units of this package's control law: force = K_p e_p + K_v e_v, moment = -K_R e_R - K_w e_w.
/**:
  ros__parameters:
    position_gain: [6.0, 6.0, 6.0]          # N/m
    velocity_gain: [4.7, 4.7, 4.7]          # N s/m
    attitude_gain: [3.0, 3.0, 0.035]        # N m
    angular_rate_gain: [0.52, 0.52, 0.025]  # N m s/rad
