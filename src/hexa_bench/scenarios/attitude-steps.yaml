# Attitude steps at 3 m: roll, pitch and yaw, each held, then level.
description: Roll 20°, pitch -15°, yaw 90° steps in attitude mode at 3 m.
duration: 12.0
mode: attitude
setpoints:
  - {t: 0.0, attitude_deg: [0.0, 0.0, 0.0], altitude: 3.0}
  - {t: 4.0, attitude_deg: [20.0, 0.0, 0.0], altitude: 3.0}
  - {t: 5.5, attitude_deg: [0.0, 0.0, 0.0], altitude: 3.0}
  - {t: 7.0, attitude_deg: [0.0, -15.0, 0.0], altitude: 3.0}
  - {t: 8.5, attitude_deg: [0.0, 0.0, 0.0], altitude: 3.0}
  - {t: 9.5, attitude_deg: [0.0, 0.0, 90.0], altitude: 3.0}
