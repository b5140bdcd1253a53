# A figure-eight of ±2 m at up to 2 m/s, twice round, the reference carrying positions only (no feed-forward).
description: Take off to 2 m, then fly a figure-eight of ±2 m at up to 2 m/s twice, positions only, nothing fed forward.
duration: 27.0
mode: position
setpoints:
  - {t: 0.0, position: [0.0, 0.0, 2.0]}
trajectory:
  figure_eight: {t: 4.0, half_width: 2.0, speed: 2.0, laps: 2, ramp: 2.0}
  feed_forward: false
