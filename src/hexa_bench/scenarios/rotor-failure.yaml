# A motor stops in a hover; the controllers are not told and must find it from motor_speed.
# Both layouts fly side by side in one world: /hexa1 the Firefly (PNPNPN), which cannot keep
# full control after any stop (see the study's rotor-failure table) and so gives up yaw, holding
# altitude and position; /hexa2 the PPNNPN vehicle (config/firefly_ppnnpn.yaml), which keeps its
# heading as well after the loss of rotor 1, 2, 3 or 4.
description: Both layouts take off to 2 m; rotor 1 of each stops at 8 s; they fly on without it to 18 s.
duration: 18.0
mode: position
vehicle: [firefly.yaml, firefly_ppnnpn.yaml]
faults:
  - {t: 8.0, rotor: 1, kind: stop}
setpoints:
  - {t: 0.0, position: [0.0, 0.0, 2.0], yaw_deg: 0.0}
