# The headline table: does each layout hold its hover when one rotor stops, in still air and in light and
# moderate Dryden turbulence (MIL-F-8785C, W20 15 and 30 kt, no mean wind)? 2 x 6 x 3 cells x 20 seeds each,
# every seed its own failure time (6-10 s), start offset and turbulence stream. `hexa_campaign rotor-failures`.
description: Both layouts lose each single rotor in a 2 m hover, in still air and in light and moderate turbulence; 20 seeded flights of 20 s per cell.
seed: 2026
duration: 20.0
altitude: 2.0
axes:
  vehicle: [firefly.yaml, firefly_ppnnpn.yaml]
  rotor: [1, 2, 3, 4, 5, 6]
  turbulence: [none, light, moderate]
  failure_time: {uniform: [6.0, 10.0]}
  offset: {uniform: [-0.2, 0.2]}
  repeats: 20
