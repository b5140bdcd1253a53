"""What the controller node does with each input, free of ROS: the loop the fuzz tests drive.

States and setpoints arrive converted to the core's frames (NED/FRD, scalar-first), stamped
in sim-time nanoseconds. Each new state gets one command; a repeated stamp (a lockstep
republish) is answered with the previous command; setpoints wait in a `SetpointSchedule`
for their stamps. Before any setpoint the vehicle holds where it is (on the ground: idle).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import replace

from hexa_common.core.rotations import heading
from hexa_common.core.trajectory import Trajectory
from hexa_common.core.vehicle import VehicleParameters
from hexa_control.control.controller import CascadedController, ControllerGains
from hexa_control.control.fault_detection import FailureDetection, Judgement, RotorFailureDetector
from hexa_control.control.interfaces import ControlOutput, FlightState, Setpoint
from hexa_control.control.setpoints import SetpointSchedule


class ControlLoop:
    """One vehicle's controller, setpoint schedule and last command."""

    def __init__(self, vehicle: VehicleParameters, gains: ControllerGains, mode: str,
                 detection: FailureDetection | None = None) -> None:
        self.controller = CascadedController(vehicle, gains)
        self.detector = RotorFailureDetector(detection or FailureDetection(), vehicle.rotor_count)
        self.mode = mode
        self.setpoints = SetpointSchedule()
        self.last_stamp: int | None = None  # ns, of the state last answered
        self.newest_stamp: int | None = None  # ns, the newest state answered: the loop's sim clock
        self.last_output: ControlOutput | None = None

    def on_setpoint(self, setpoint: Setpoint | Trajectory, stamp_ns: int) -> bool:
        """Queue a setpoint (or a trajectory, its time 0 at the stamp) for its stamp; False when the queue is
        full (and it is dropped)."""
        return self.setpoints.push(stamp_ns, setpoint)

    def on_state(self, state: FlightState, stamp_ns: int) -> ControlOutput | None:
        """The command for a new state; None for a repeat of the last one (send the last command again)."""
        if stamp_ns == self.last_stamp and self.last_output is not None:
            return None
        setpoint = self.setpoints.take_due(stamp_ns)
        if setpoint is None:
            setpoint = Setpoint(state.position, yaw=heading(state.quaternion),
                                attitude=state.quaternion if self.mode == 'attitude' else None)
            self.setpoints.hold(setpoint)
        last = self.last_stamp
        dt = 0.0 if last is None or stamp_ns < last else (stamp_ns - last) * 1e-9
        output = self.controller.update(state, setpoint, dt)
        if self.detector.detected and not output.idle:  # a rotor found stopped is probed, to see it restart
            output = replace(output, rotor_speeds=self.detector.probed(output.rotor_speeds))
        self.last_stamp, self.last_output = stamp_ns, output
        self.newest_stamp = stamp_ns if self.newest_stamp is None else max(self.newest_stamp, stamp_ns)
        return output

    def on_rotor_speeds(self, measured: Sequence[float], stamp_ns: int) -> Judgement:
        """Measured rotor speeds, judged against the last command and the loop's sim clock: rotors newly
        found stopped, which the mix leaves out from now on, and rotors found turning again, which it takes back."""
        if self.last_output is None:
            return Judgement()
        judgement = self.detector.update(self.last_output.rotor_speeds, measured, stamp_ns, self.newest_stamp)
        if judgement.found or judgement.restored:
            self.controller.set_failed_rotors(sorted(self.detector.detected))
        return judgement

    def configure(self, vehicle: VehicleParameters, gains: ControllerGains, mode: str,
                  detection: FailureDetection | None = None) -> None:
        """New figures, gains or mode; a new mode forgets the setpoints (they meant something else)."""
        if detection is not None:
            self.detector.settings = detection
        if vehicle != self.controller.vehicle:
            self.controller = CascadedController(vehicle, gains, failed=sorted(self.detector.detected))
        elif gains != self.controller.gains:
            self.controller.configure(gains)
        if mode != self.mode:
            self.mode = mode
            self.setpoints.clear()
