"""What the controller node does with each input, free of ROS: the loop the fuzz tests drive.

States and setpoints arrive converted to the core's frames (NED/FRD, scalar-first), stamped
in sim-time nanoseconds. Each new state gets one command; a repeated stamp (a lockstep
republish) is answered with the previous command; setpoints wait in a `SetpointSchedule`
for their stamps. Before any setpoint the vehicle holds where it is (on the ground: idle).

Rotor speeds are judged by stamp, so that the order in which a node happens to take a period's
odometry and motor_speed cannot change a command (a lockstep run is the same however the CPUs
are shared): a reading of stamp s is held against the command in force over the period it ends
(the one answered for the newest state before s), and a rotor it finds stopped (or turning again)
changes the mix from the second state after s on. A node's executor takes its subscriptions in
turn, so it judges the reading of s at the latest once it has answered the state after s (a
loaded CPU delays it by that much, never more): by the second state after s it always has.
"""

from __future__ import annotations

from collections import OrderedDict
from collections.abc import Sequence

from hexa_common.core.rotations import heading
from hexa_common.core.trajectory import Trajectory
from hexa_common.core.vehicle import VehicleParameters
from hexa_control.control.controller import CascadedController, ControllerGains
from hexa_control.control.fault_detection import FailureDetection, Judgement, RotorFailureDetector
from hexa_control.control.interfaces import ControlOutput, FlightState, Setpoint
from hexa_control.control.setpoints import SetpointSchedule

COMMANDS_KEPT = 8  # commands remembered by state stamp, to judge a reading against the one it measured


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
        self._commands: OrderedDict[int, tuple[float, ...]] = OrderedDict()  # by the stamp of the state answered
        self._mix_changes: list[tuple[int, tuple[int, ...]]] = []  # (reading stamp, rotors declared after it)
        self.mixed_out: tuple[int, ...] = ()  # rotors (from 0) the mix leaves out now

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
        self._change_mix_due(last, stamp_ns)
        dt = 0.0 if last is None or stamp_ns < last else (stamp_ns - last) * 1e-9
        output = self.controller.update(state, setpoint, dt)
        if self.mixed_out and not output.idle:  # a rotor found stopped is probed, to see it restart
            output = output.with_rotor_speeds(self.detector.probed(output.rotor_speeds, self.mixed_out))
        self.last_stamp, self.last_output = stamp_ns, output
        self._commands[stamp_ns] = output.rotor_speeds
        while len(self._commands) > COMMANDS_KEPT:
            self._commands.popitem(last=False)
        self.newest_stamp = stamp_ns if self.newest_stamp is None else max(self.newest_stamp, stamp_ns)
        return output

    def on_rotor_speeds(self, measured: Sequence[float], stamp_ns: int) -> Judgement:
        """Measured rotor speeds, judged against the last command and the loop's sim clock: rotors newly
        found stopped, which the mix leaves out from now on, and rotors found turning again, which it takes back."""
        commanded = self._command_measured_by(stamp_ns)
        if commanded is None:
            return Judgement()
        judgement = self.detector.update(commanded, measured, stamp_ns, self.newest_stamp)
        if judgement.found or judgement.restored:
            self._mix_changes.append((stamp_ns, tuple(sorted(self.detector.detected))))
        return judgement

    def _command_measured_by(self, stamp_ns: int) -> tuple[float, ...] | None:
        """The command in force over the period a reading of stamp_ns ends: the newest answered before it. A
        reading older than every command kept goes to the detector with the oldest, which refuses it as stale
        (and lets it end a streak it contradicts); one of the first state's stamp has nothing to be judged by."""
        if not self._commands:
            return None
        before = [stamp for stamp in self._commands if stamp < stamp_ns]
        if before:
            return self._commands[max(before)]
        oldest = next(iter(self._commands))
        return self._commands[oldest] if stamp_ns < oldest else None

    def _change_mix_due(self, last: int | None, stamp_ns: int) -> None:
        """Before the state of stamp_ns is answered: the mix changes of readings older than the last state
        answered (`last`), which is after them and before this one."""
        if last is None or stamp_ns <= last:
            return
        due = [change for change in self._mix_changes if change[0] < last]
        if due:
            self._mix_changes = [change for change in self._mix_changes if change[0] >= last]
            self.mixed_out = due[-1][1]
            self.controller.set_failed_rotors(list(self.mixed_out))

    def configure(self, vehicle: VehicleParameters, gains: ControllerGains, mode: str,
                  detection: FailureDetection | None = None) -> None:
        """New figures, gains or mode; a new mode forgets the setpoints (they meant something else)."""
        if detection is not None:
            self.detector.settings = detection
        if vehicle != self.controller.vehicle:
            self.controller = CascadedController(vehicle, gains, failed=list(self.mixed_out))
        elif gains != self.controller.gains:
            self.controller.configure(gains)
        if mode != self.mode:
            self.mode = mode
            self.setpoints.clear()
