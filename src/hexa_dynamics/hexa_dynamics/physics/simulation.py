"""One simulated vehicle, free of ROS: its model, state, commands, failsafe, counters.

The dynamics node feeds it rotor-speed commands and the world (`world.World`) advances it
with every other vehicle on the world's clock (`sim_clock.SimClock`, which holds the step
index and `WorldParameters`, what all vehicles share); a simulator on its own keeps a clock
of its own. `VehicleSetup` says how it is simulated and shown. Every step integrates the
configured dt, never a measured interval. The core's frames (NED/FRD, scalar-first
quaternions) apply throughout; `frames` converts for output.
"""

from __future__ import annotations

import math
from collections import Counter
from collections.abc import Callable, Sequence
from dataclasses import dataclass

from hexa_common.core.frames import FrameConvention, frame_convention
from hexa_common.core.refusals import Refusal
from hexa_common.core.rotations import yaw_quaternion
from hexa_common.core.vehicle import VehicleParameters
from hexa_dynamics.physics.cores import advance, advance_in_air, make_core_model
from hexa_dynamics.physics.rigid_body import MultirotorModel
from hexa_dynamics.physics.sim_clock import SimClock
from hexa_dynamics.physics.state import VehicleState
from hexa_dynamics.physics.stiffness import check_integrable
from hexa_dynamics.physics.vehicle_sensors import VehicleSensors
from hexa_dynamics.physics.vehicle_setup import VehicleSetup
from hexa_dynamics.physics.wind import WindField
from hexa_dynamics.physics.world_parameters import WorldParameters


class CommandRefusal(Refusal):
    """Why a command message was not used. The value is its counter name in /diagnostics."""

    NON_FINITE = 'rejected_non_finite'
    WRONG_LENGTH = 'rejected_wrong_length'
    UNKNOWN_NAME = 'rejected_unknown_rotor_name'
    STALE_STAMP = 'rejected_stale_stamp'
    FUTURE_STAMP = 'rejected_future_stamp'
    DUPLICATE_STAMP = 'duplicate_answer'


# Every count a Simulator keeps, in the order /diagnostics lists them.
COUNTER_NAMES = ('states_published', 'commands_received', 'commands_accepted', 'command_stamps_accepted',
                 'clamped_speeds', *(refusal.counter for refusal in CommandRefusal), 'failsafe_events',
                 'model_halted')


def _abridged(values: Sequence[object], shown: int = 8) -> str:
    """The first few of values, as a list, and how many more there are: a detail of bounded size."""
    listed = ', '.join(repr(v)[:40] for v in values[:shown])
    return f'[{listed}, ... {len(values) - shown} more]' if len(values) > shown else f'[{listed}]'


@dataclass(frozen=True)
class CommandVerdict:
    """The outcome of one command message."""

    accepted: bool
    rejection: CommandRefusal | None = None
    detail: str = ''
    clamped: bool = False  # accepted, but some speeds were outside [0, max_rotor_speed]


class Simulator:
    """One vehicle's model, state and command handling, on the world's clock and under its settings."""

    def __init__(self, vehicle: VehicleParameters, setup: VehicleSetup | None = None,
                 world: WorldParameters | None = None, clock: SimClock | None = None) -> None:
        """On a world's `clock`, or alone, on a clock of its own with the settings `world`."""
        if clock is not None and world is not None:
            raise ValueError('a vehicle on a world\'s clock takes the world\'s settings from it')
        self.vehicle = vehicle
        self.setup = setup if setup is not None else VehicleSetup()
        self._owns_clock = clock is None
        self.clock = SimClock(world if world is not None else WorldParameters()) if clock is None else clock
        self.check(vehicle, self.world)
        self.frames: FrameConvention = frame_convention(self.setup.frame_convention, self.setup.frame_prefix)
        self.model: MultirotorModel = make_core_model(self.world.physics_core, self.setup.attitude_representation,
                                                      vehicle)
        start = self.frames.position_to_core(self.setup.initial_position)
        # An airborne start is trimmed: rotors at hover speed, so a hover command holds it.
        airborne = start[2] < 0.0
        self.state: VehicleState = self.model.initial_state(
            position=start, quaternion=yaw_quaternion(self.frames.yaw_to_core(self.setup.initial_yaw)),
            rotor_speeds=[vehicle.hover_rotor_speed if airborne else 0.0] * vehicle.rotor_count,
        )
        self.command: tuple[float, ...] = (0.0,) * vehicle.rotor_count
        self.counters: Counter[str] = Counter()
        self.failsafe_active = True  # motors stay at zero until the first valid command
        self._last_command_step: int | None = None
        self._last_command_stamp: int | None = None
        self.halted_reason = ''  # set when the model cannot go on (Euler gimbal lock)
        self.answered = False  # lockstep: the current state's command has been taken
        self.air: WindField | None = None  # the wind this vehicle feels, when its world models the air
        self.sensors: VehicleSensors | None = None  # its IMU and odometry, when its world measures

    # -- time: the clock's -----------------------------------------------------------------

    @property
    def world(self) -> WorldParameters:
        """The settings every vehicle of the world shares (its clock holds them)."""
        return self.clock.settings

    @property
    def step_index(self) -> int:
        return self.clock.step_index

    @property
    def time_ns(self) -> int:
        """Sim time of the current state, exact integer nanoseconds."""
        return self.clock.time_ns

    def ns_at(self, step_index: int) -> int:
        return self.clock.ns_at(step_index)

    @property
    def period_ns(self) -> int:
        """Sim time between two published states, ns."""
        return self.clock.period_ns

    def join(self, clock: SimClock) -> None:
        """Go over to a world's clock (`World` does it for the vehicles it is given); both at one step."""
        if clock.step_index != self.clock.step_index or clock.settings != self.world:
            raise ValueError('a vehicle joins a world at the world\'s step and with its settings')
        self.clock, self._owns_clock = clock, False

    # -- commands -------------------------------------------------------------------------

    def check_command(self, names: Sequence[str], speeds: Sequence[float]) -> tuple[CommandVerdict, tuple[float, ...]]:
        """Validate one command: rotor count, names, finiteness; clamp to the motor range."""
        rotor_names = self.vehicle.rotor_names
        count = len(rotor_names)
        if len(speeds) != count:
            return CommandVerdict(False, CommandRefusal.WRONG_LENGTH, f'{len(speeds)} velocities, expected {count}'), ()
        ordered = list(speeds)
        if names:
            if len(names) != count or sorted(names) != sorted(rotor_names):
                unknown = sorted(set(names) - set(rotor_names))
                detail = f'{len(names)} names {_abridged(names)}'
                detail += f' (unknown {_abridged(unknown)})' if unknown else ''
                detail += f', expected {list(rotor_names)}'
                return CommandVerdict(False, CommandRefusal.UNKNOWN_NAME, detail), ()
            by_name = dict(zip(names, speeds))
            ordered = [by_name[n] for n in rotor_names]
        if not all(math.isfinite(v) for v in ordered):
            return CommandVerdict(False, CommandRefusal.NON_FINITE, f'velocities {ordered!r}'), ()
        clamped = self.model.clamp_command(ordered)
        return CommandVerdict(True, clamped=clamped != tuple(float(v) for v in ordered)), clamped

    def submit(self, names: Sequence[str], speeds: Sequence[float], stamp_ns: int | None = None) -> CommandVerdict:
        """Take a command. In lockstep, only one stamped with the current state's time counts.

        Free-running, a stamp of 0 (or none) means "now"; any other stamp must be no later
        than the current sim time and later than the last command's: a future, an older or
        a repeated stamp is refused and counted, as in lockstep.
        """
        return self.submit_decoded(stamp_ns, lambda: (names, speeds))

    def submit_decoded(self, stamp_ns: int | None,
                       decode: Callable[[], tuple[Sequence[str], Sequence[float]]]) -> CommandVerdict:
        """`submit`, with the names and speeds from decode(), called only once the stamp is acceptable:
        a node decodes a message only then, so a flood of stale commands costs no deserialisation."""
        self.counters['commands_received'] += 1  # each is also counted once as accepted or by its rejection
        if self.world.lockstep and (stamp_ns is None or stamp_ns != self.time_ns or self.answered):
            verdict = self._stamp_rejection(stamp_ns)
            self.counters[verdict.rejection.value] += 1
            return verdict
        if not self.world.lockstep and stamp_ns:
            verdict = self._free_running_stamp_rejection(stamp_ns)
            if verdict is not None:
                self.counters[verdict.rejection.value] += 1
                return verdict
        verdict, command = self.check_command(*decode())
        if not verdict.accepted:
            self.counters[verdict.rejection.value] += 1
            return verdict
        if verdict.clamped:
            self.counters['clamped_speeds'] += 1
        self.counters['commands_accepted'] += 1
        if stamp_ns != self._last_command_stamp:  # what a recorder that keeps one per stamp will hold
            self.counters['command_stamps_accepted'] += 1
            self._last_command_stamp = stamp_ns
        self.command = command
        self._last_command_step = self.step_index
        self.answered = self.world.lockstep
        if self.failsafe_active:
            self.failsafe_active = False
        return verdict

    def _free_running_stamp_rejection(self, stamp_ns: int) -> CommandVerdict | None:
        last = self._last_command_stamp
        if stamp_ns > self.time_ns:
            return CommandVerdict(False, CommandRefusal.FUTURE_STAMP, f'stamp {stamp_ns} ns is ahead of sim time '
                                  f'{self.time_ns} ns')
        if last and stamp_ns == last:
            return CommandVerdict(False, CommandRefusal.DUPLICATE_STAMP, f'stamp {stamp_ns} ns was already taken')
        if last and stamp_ns < last:
            return CommandVerdict(False, CommandRefusal.STALE_STAMP, f'stamp {stamp_ns} ns is older than the last '
                                  f'command ({last} ns)')
        return None

    def _stamp_rejection(self, stamp_ns: int | None) -> CommandVerdict:
        now = self.time_ns
        if stamp_ns is not None and (stamp_ns == now - self.period_ns or (stamp_ns == now and self.answered)):
            return CommandVerdict(False, CommandRefusal.DUPLICATE_STAMP, f'stamp {stamp_ns} ns was already answered')
        if stamp_ns is not None and stamp_ns > now:
            return CommandVerdict(False, CommandRefusal.FUTURE_STAMP,
                                  f'stamp {stamp_ns} ns is ahead of the state {now} ns')
        return CommandVerdict(False, CommandRefusal.STALE_STAMP, f'stamp {stamp_ns} ns, awaiting {now} ns')

    # -- stepping -------------------------------------------------------------------------

    def advance(self, steps: int) -> None:
        """Integrate `steps` physics steps and move this simulator's own clock on (a world's vehicles
        are advanced by the world, which moves its clock once for all of them)."""
        if not self._owns_clock:
            raise RuntimeError('a vehicle of a world advances with the world (World.advance)')
        self.integrate(steps)
        self.clock.step_index += steps

    def integrate(self, steps: int) -> None:
        """Integrate `steps` physics steps from the clock's current step, with the current command (and the
        failsafe); the clock is the caller's to move on.

        The steps go to the model in runs under one command (a whole publish period, unless
        the failsafe's timeout falls inside it), so a compiled model takes them in one call.
        """
        step_index = self.clock.step_index
        dt = self.world.dt
        timeout_steps = self.world.command_timeout * self.world.physics_rate
        free_running = not self.world.lockstep
        self.answered = False
        while steps > 0:
            watching = (free_running and timeout_steps > 0.0 and not self.failsafe_active
                        and self._last_command_step is not None)
            run = steps
            if watching:  # stop the run at the step after which the timeout has passed
                run = min(steps, max(1, math.ceil(timeout_steps - (step_index - self._last_command_step))))
            command = (0.0,) * self.vehicle.rotor_count if self.failsafe_active else self.command
            if not self.halted_reason:
                error = self._integrate_run(command, step_index, run, dt)
                if error is not None:  # GimbalLockError, NonFiniteStateError
                    # The state stays at the last good values; time goes on so clients never stall.
                    self.halted_reason = str(error)
                    self.counters['model_halted'] += 1
            step_index += run
            steps -= run
            if watching and step_index - self._last_command_step >= timeout_steps:
                self.failsafe_active = True
                self.counters['failsafe_events'] += 1

    def _integrate_run(self, command: tuple[float, ...], step_index: int, steps: int,
                       dt: float) -> ArithmeticError | None:
        """`steps` steps under one command from step_index: in one call in still air; in moving air each under
        the wind of its own start, held over the step (`advance_in_air`)."""
        if self.air is None:
            self.state, _, error = advance(self.model, self.state, command, dt, steps)
        else:
            self.state, _, error = advance_in_air(self.model, self.state, command, dt, steps, air=self.air,
                                                  time_at=lambda k: self.clock.ns_at(step_index + k) * 1e-9)
        return error

    @staticmethod
    def check(vehicle: VehicleParameters, world: WorldParameters, rotor_count: int | None = None) -> None:
        """Refuse, naming the parameter, figures the fixed step cannot integrate or a running node cannot take."""
        tau = vehicle.motor_time_constant
        if 0.0 < tau < world.dt:
            raise ValueError(
                f'motor_time_constant {tau:g} s is shorter than the physics step {world.dt:g} s, which cannot '
                f'integrate it stably; use 0 (ideal motors) or at least {world.dt:g} s (or raise physics_rate)')
        check_integrable(vehicle, world.dt)  # drag, inertia: every other fast mode against RK4's bound
        if rotor_count is not None and vehicle.rotor_count != rotor_count:
            raise ValueError(f'rotor_angles: the number of rotors ({rotor_count}) cannot change while the node runs')

    def reconfigure(self, vehicle: VehicleParameters, setup: VehicleSetup,
                    world: WorldParameters | None = None) -> None:
        """Apply run-time parameter changes, carrying the state across a model change; `world`, new settings
        for a simulator on its own clock (a world's vehicles get the world's from its clock)."""
        if world is not None and world != self.world and not self._owns_clock:
            raise ValueError('a vehicle of a world takes new world settings from the world (World.reconfigure)')
        world = self.world if world is None else world
        self.check(vehicle, world, self.vehicle.rotor_count)
        model = make_core_model(world.physics_core, setup.attitude_representation, vehicle)
        old = self.model
        state = model.initial_state(
            position=self.state.position, quaternion=old.quaternion(self.state), velocity=self.state.velocity,
            angular_velocity=self.state.angular_velocity, rotor_speeds=self.state.rotor_speeds,
        )
        self.vehicle, self.setup, self.model, self.state = vehicle, setup, model, state
        self.clock.settings = world
        self.command = model.clamp_command(self.command)
        self.halted_reason = ''
