description: Hover at 2 m in a 3 m/s east wind with light turbulence, meet a 4 m/s gust from the south at 6 s, then fly a 2 m leg.
duration: 16.0
mode: position
wind:
  mean: [3.0, 0.0, 0.0]         # m/s ENU: from the west
  turbulence: light             # MIL-F-8785C, W20 = 15 kt
  seed: 7
  gusts:
    - {t: 6.0, amplitude: [0.0, 4.0, 0.0], length: 8.0, hold: 3.0}
setpoints:
  - {t: 0.0, position: [0.0, 0.0, 2.0]}
  - {t: 11.0, position: [2.0, 0.0, 2.0]}
