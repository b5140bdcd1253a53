# A small campaign to try the machinery: 2 layouts x 2 rotors x 4 winds x 2 seeds = 32 flights of 6 s.
description: Each layout loses rotor 1 or 5 at 2 s of a 6 s hover, still or in a 3 m/s wind, with or without light turbulence.
seed: 1
duration: 6.0
altitude: 2.0
axes:
  vehicle: [firefly.yaml, firefly_ppnnpn.yaml]
  rotor: [1, 5]
  failure_time: [2.0]
  wind_speed: [0.0, 3.0]
  turbulence: [none, light]
  offset: {uniform: [-0.2, 0.2]}
  repeats: 2
