# The README's main job: a short flight, then the Euler-vs-quaternion study at modest N.
description: Take off, fly two waypoints and come back, then run the bench study up to N = 1e5.
duration: 12.0
mode: position
euler_shadow: true
study: {max_n: 100000, repeats: 2, count: 9}
setpoints:
  - {t: 0.0, position: [0.0, 0.0, 1.5]}
  - {t: 4.0, position: [1.5, 0.0, 1.5], yaw_deg: 45.0}
  - {t: 8.0, position: [0.0, 0.0, 1.5]}
