# A full flip about the pitch axis, through 90° pitch, with the Euler-model shadow recorded.
description: Climb to 10 m, flip once about the pitch axis in 1.5 s, level out and hold.
duration: 9.0
mode: attitude
euler_shadow: true      # an Euler-model copy of vehicle 1 flies the same commands; the bench records both
expect_euler_halt: true # the copy cannot pass 90° pitch: its halt is the point, not a failure
setpoints:
  - {t: 0.0, attitude_deg: [0.0, 0.0, 0.0], altitude: 10.0}
  - {t: 4.0, flip_duration: 1.5, altitude: 10.0}
