# Take off to 1 m and hold. Copy this file and edit it to make a scenario of your own.
description: Take off from the ground to a 1 m hover and hold it.
duration: 10.0          # s of sim time
mode: position          # controller mode: position or attitude
setpoints:              # positions relative to each vehicle's start, ENU (x east, y north, z up), m
  - {t: 0.0, position: [0.0, 0.0, 1.0], yaw_deg: 0.0}
