# A 2 m square at 2 m altitude, then back home.
description: Fly a 2 m square at 2 m altitude and return.
duration: 22.0
mode: position
setpoints:
  - {t: 0.0, position: [0.0, 0.0, 2.0]}
  - {t: 4.0, position: [2.0, 0.0, 2.0]}
  - {t: 8.0, position: [2.0, 2.0, 2.0]}
  - {t: 12.0, position: [0.0, 2.0, 2.0]}
  - {t: 16.0, position: [0.0, 0.0, 2.0]}
