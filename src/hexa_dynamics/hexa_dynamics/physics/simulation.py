"""One simulated vehicle, free of ROS: its model, state, sim clock, commands, failsafe, counters.

The dynamics node feeds it rotor-speed commands and the world (`world.World`) advances it
with every other vehicle on one clock; `VehicleSetup` says how it is simulated and shown,
`WorldParameters` what all vehicles share. Sim time is an exact count of physics steps:
step k happens at k / physics_rate seconds, kept in integer nanoseconds, and every step
integrates the configured dt, never a measured interval. The core's frames (NED/FRD, scalar-first
quaternions) apply throughout; `frames` converts for output.
"""

from __future__ import annotations

import enum
import math
from collections import Counter
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from fractions import Fraction

from hexa_dynamics.physics.cores import advance, make_core_model
from hexa_dynamics.physics.frames import FrameConvention, frame_convention
from hexa_dynamics.physics.model import MODELS
from hexa_dynamics.physics.parameter_spec import check_described, described
from hexa_dynamics.physics.params import VehicleParameters
from hexa_dynamics.physics.rigid_body import MultirotorModel
from hexa_dynamics.physics.rotations import yaw_quaternion
from hexa_dynamics.physics.state import VehicleState
from hexa_dynamics.physics.stiffness import check_integrable
from hexa_dynamics.physics.world_parameters import WorldParameters


@dataclass(frozen=True)
class VehicleSetup:
    """How one vehicle of the world is simulated and shown: its model, frames and start pose."""

    attitude_representation: str = described(
        'quaternion', 'Attitude model integrated: quaternion or euler (ZYX angles, singular at pitch +-90 deg).',
        choices=tuple(MODELS),
    )
    frame_convention: str = described(
        'enu', 'Output frames: enu (odom, base_link; REP-103) or ned (odom_ned, base_link_frd; REP-147).',
        choices=('enu', 'ned'), read_only=True,
    )
    frame_prefix: str = described(
        '', "Prefix of the frame ids, e.g. 'hexa2/' when several vehicles share one graph.", read_only=True
    )
    initial_position: tuple[float, float, float] = described(
        (0.0, 0.0, 0.0), 'Start position [x, y, z] in the output world frame, m.', read_only=True
    )  # m
    initial_yaw: float = described(
        0.0, 'Start heading in the output world frame, rad.', minimum=-2.0 * math.pi, maximum=2.0 * math.pi,
        read_only=True,
    )  # rad
    command_source: str = described(
        '', "Namespace whose command/motor_speed this vehicle flies, e.g. '/hexa1' for an Euler shadow of "
        "/hexa1; '' = its own command/motor_speed.", read_only=True,
    )

    def __post_init__(self) -> None:
        object.__setattr__(self, 'initial_position', tuple(float(v) for v in self.initial_position))
        check_described(self)  # the choices of the model and frames, the range of initial_yaw
        if len(self.initial_position) != 3 or not all(math.isfinite(v) for v in self.initial_position):
            raise ValueError(f'initial_position must be three finite numbers, got {self.initial_position!r}')
        if self.command_source and not self.command_source.startswith('/'):
            raise ValueError(f"command_source must be an absolute namespace such as '/hexa1', "
                             f'got {self.command_source!r}')

    @property
    def command_topic(self) -> str:
        """The topic this vehicle takes its rotor commands from, relative unless it follows another."""
        return f'{self.command_source.rstrip("/")}/command/motor_speed' if self.command_source \
            else 'command/motor_speed'


class Rejection(enum.Enum):
    """Why a command message was not used. The value is its counter name in /diagnostics."""

    NON_FINITE = 'rejected_non_finite'
    WRONG_LENGTH = 'rejected_wrong_length'
    UNKNOWN_NAME = 'rejected_unknown_rotor_name'
    STALE_STAMP = 'rejected_stale_stamp'
    FUTURE_STAMP = 'rejected_future_stamp'
    DUPLICATE_STAMP = 'duplicate_answer'


# Every count a Simulator keeps, in the order /diagnostics lists them.
COUNTER_NAMES = ('states_published', 'commands_received', 'commands_accepted', 'command_stamps_accepted',
                 'clamped_speeds', *(rejection.value for rejection in Rejection), 'failsafe_events', 'model_halted')


def _abridged(values: Sequence[object], shown: int = 8) -> str:
    """The first few of values, as a list, and how many more there are: a detail of bounded size."""
    listed = ', '.join(repr(v)[:40] for v in values[:shown])
    return f'[{listed}, ... {len(values) - shown} more]' if len(values) > shown else f'[{listed}]'


@dataclass(frozen=True)
class CommandVerdict:
    """The outcome of one command message."""

    accepted: bool
    rejection: Rejection | None = None
    detail: str = ''
    clamped: bool = False  # accepted, but some speeds were outside [0, max_rotor_speed]


class Simulator:
    """One vehicle's model, state, sim clock and command handling, under the world's settings."""

    def __init__(self, vehicle: VehicleParameters, setup: VehicleSetup | None = None,
                 world: WorldParameters | None = None) -> None:
        self.vehicle = vehicle
        self.setup = setup if setup is not None else VehicleSetup()
        self.world = world if world is not None else WorldParameters()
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
        self.step_index = 0
        self.command: tuple[float, ...] = (0.0,) * vehicle.rotor_count
        self.counters: Counter[str] = Counter()
        self.failsafe_active = True  # motors stay at zero until the first valid command
        self._last_command_step: int | None = None
        self._last_command_stamp: int | None = None
        self.halted_reason = ''  # set when the model cannot go on (Euler gimbal lock)
        ns_per_step = Fraction(10**9) / Fraction(self.world.physics_rate)  # exact, whatever the rate
        self._ns_per_step = (ns_per_step.numerator, ns_per_step.denominator)  # integer maths on each read
        self.answered = False  # lockstep: the current state's command has been taken

    # -- time -----------------------------------------------------------------------------

    @property
    def time_ns(self) -> int:
        """Sim time of the current state, exact integer nanoseconds."""
        return self.ns_at(self.step_index)

    def ns_at(self, step_index: int) -> int:
        numerator, denominator = self._ns_per_step
        return step_index * numerator // denominator  # = int(step_index * Fraction), steps >= 0

    @property
    def period_ns(self) -> int:
        """Sim time between two published states, ns."""
        return self.ns_at(self.world.steps_per_publish)

    # -- commands -------------------------------------------------------------------------

    def check_command(self, names: Sequence[str], speeds: Sequence[float]) -> tuple[CommandVerdict, tuple[float, ...]]:
        """Validate one command: rotor count, names, finiteness; clamp to the motor range."""
        rotor_names = self.vehicle.rotor_names
        count = len(rotor_names)
        if len(speeds) != count:
            return CommandVerdict(False, Rejection.WRONG_LENGTH, f'{len(speeds)} velocities, expected {count}'), ()
        ordered = list(speeds)
        if names:
            if len(names) != count or sorted(names) != sorted(rotor_names):
                unknown = sorted(set(names) - set(rotor_names))
                detail = f'{len(names)} names {_abridged(names)}'
                detail += f' (unknown {_abridged(unknown)})' if unknown else ''
                return CommandVerdict(False, Rejection.UNKNOWN_NAME, detail + f', expected {list(rotor_names)}'), ()
            by_name = dict(zip(names, speeds))
            ordered = [by_name[n] for n in rotor_names]
        if not all(math.isfinite(v) for v in ordered):
            return CommandVerdict(False, Rejection.NON_FINITE, f'velocities {ordered!r}'), ()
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
            return CommandVerdict(False, Rejection.FUTURE_STAMP, f'stamp {stamp_ns} ns is ahead of sim time '
                                  f'{self.time_ns} ns')
        if last and stamp_ns == last:
            return CommandVerdict(False, Rejection.DUPLICATE_STAMP, f'stamp {stamp_ns} ns was already taken')
        if last and stamp_ns < last:
            return CommandVerdict(False, Rejection.STALE_STAMP, f'stamp {stamp_ns} ns is older than the last '
                                  f'command ({last} ns)')
        return None

    def _stamp_rejection(self, stamp_ns: int | None) -> CommandVerdict:
        now = self.time_ns
        if stamp_ns is not None and (stamp_ns == now - self.period_ns or (stamp_ns == now and self.answered)):
            return CommandVerdict(False, Rejection.DUPLICATE_STAMP, f'stamp {stamp_ns} ns was already answered')
        if stamp_ns is not None and stamp_ns > now:
            return CommandVerdict(False, Rejection.FUTURE_STAMP, f'stamp {stamp_ns} ns is ahead of the state {now} ns')
        return CommandVerdict(False, Rejection.STALE_STAMP, f'stamp {stamp_ns} ns, awaiting {now} ns')

    # -- stepping -------------------------------------------------------------------------

    def advance(self, steps: int) -> None:
        """Integrate `steps` physics steps with the current command (and the failsafe).

        The steps go to the model in runs under one command (a whole publish period, unless
        the failsafe's timeout falls inside it), so a compiled model takes them in one call.
        """
        dt = self.world.dt
        timeout_steps = self.world.command_timeout * self.world.physics_rate
        free_running = not self.world.lockstep
        self.answered = False
        while steps > 0:
            watching = (free_running and timeout_steps > 0.0 and not self.failsafe_active
                        and self._last_command_step is not None)
            run = steps
            if watching:  # stop the run at the step after which the timeout has passed
                run = min(steps, max(1, math.ceil(timeout_steps - (self.step_index - self._last_command_step))))
            command = (0.0,) * self.vehicle.rotor_count if self.failsafe_active else self.command
            if not self.halted_reason:
                self.state, _, error = advance(self.model, self.state, command, dt, run)
                if error is not None:  # GimbalLockError, NonFiniteStateError
                    # The state stays at the last good values; time goes on so clients never stall.
                    self.halted_reason = str(error)
                    self.counters['model_halted'] += 1
            self.step_index += run
            steps -= run
            if watching and self.step_index - self._last_command_step >= timeout_steps:
                self.failsafe_active = True
                self.counters['failsafe_events'] += 1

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

    def reconfigure(self, vehicle: VehicleParameters, setup: VehicleSetup, world: WorldParameters) -> None:
        """Apply run-time parameter changes, carrying the state across a model change."""
        self.check(vehicle, world, self.vehicle.rotor_count)
        model = make_core_model(world.physics_core, setup.attitude_representation, vehicle)
        old = self.model
        state = model.initial_state(
            position=self.state.position, quaternion=old.quaternion(self.state), velocity=self.state.velocity,
            angular_velocity=self.state.angular_velocity, rotor_speeds=self.state.rotor_speeds,
        )
        self.vehicle, self.setup, self.world, self.model, self.state = vehicle, setup, world, model, state
        self.command = model.clamp_command(self.command)
        self.halted_reason = ''
