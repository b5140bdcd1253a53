# A motor stops in a hover; the controller is not told and must find it from motor_speed.
# The Firefly (PNPNPN) cannot keep full control after any stop (see the study's rotor-failure
# table): it gives up yaw and holds altitude and position. rotor-failure-ppnnpn flies the
# PPNNPN vehicle, which keeps its heading as well after the loss of rotor 1, 2, 3 or 4.
description: Take off to 2 m; rotor 1 stops at 8 s; fly on without it to 18 s.
duration: 18.0
mode: position
vehicle: firefly.yaml
faults:
  - {t: 8.0, rotor: 1, kind: stop}
setpoints:
  - {t: 0.0, position: [0.0, 0.0, 2.0], yaw_deg: 0.0}
