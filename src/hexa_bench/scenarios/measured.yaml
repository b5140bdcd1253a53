# The waypoints square flown on measured data: RotorS's ADIS16448 IMU and a motion-capture odometry.
description: Fly the 2 m square on measured odometry and IMU (RotorS's ADIS16448 figures), judged by the truth.
duration: 22.0
mode: position
sensors:
  imu: default
  odometry: default
  seed: 1
setpoints:
  - {t: 0.0, position: [0.0, 0.0, 2.0]}
  - {t: 4.0, position: [2.0, 0.0, 2.0]}
  - {t: 8.0, position: [2.0, 2.0, 2.0]}
  - {t: 12.0, position: [0.0, 2.0, 2.0]}
  - {t: 16.0, position: [0.0, 0.0, 2.0]}
