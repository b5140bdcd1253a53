# The rotor-failure scenario with the PPNNPN vehicle (hexa_dynamics config/firefly_ppnnpn.yaml),
# whose single stops of rotors 1-4 leave full control: it should hold its heading too.
description: The PPNNPN vehicle takes off to 2 m; rotor 1 stops at 8 s; it flies on, heading held, to 18 s.
duration: 18.0
mode: position
vehicle: firefly_ppnnpn.yaml
faults:
  - {t: 8.0, rotor: 1, kind: stop}
setpoints:
  - {t: 0.0, position: [0.0, 0.0, 2.0], yaw_deg: 0.0}
