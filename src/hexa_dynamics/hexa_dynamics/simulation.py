"""The simulator behind the dynamics node, free of ROS: time, commands, failsafe, counters.

The node feeds it rotor-speed commands and asks it to advance; it owns the model, the
state and the sim clock. Sim time is an exact count of physics steps: step k happens at
k / physics_rate seconds, kept in integer nanoseconds, and every step integrates the
configured dt, never a measured interval. The core's frames (NED/FRD, scalar-first
quaternions) apply throughout; `frames` converts for output.
"""

from __future__ import annotations

import enum
import math
from collections import Counter
from collections.abc import Sequence
from dataclasses import dataclass
from fractions import Fraction

from hexa_dynamics.frames import FrameConvention, frame_convention
from hexa_dynamics.model import (
    MODELS,
    GimbalLockError,
    MultirotorModel,
    NonFiniteStateError,
    VehicleState,
    make_model,
)
from hexa_dynamics.parameter_spec import described
from hexa_dynamics.params import VehicleParameters
from hexa_dynamics.rotations import yaw_quaternion

_RATE_TOLERANCE = 1e-9
MAX_FUTURE_COMMANDS = 100_000  # lockstep_follow: bounds the queue against a runaway leader


@dataclass(frozen=True)
class SimulationParameters:
    """How the dynamics node runs the model: rates, time, frames and start pose."""

    attitude_representation: str = described(
        'quaternion', 'Attitude model integrated: quaternion or euler (ZYX angles, singular at pitch +-90 deg).',
        choices=tuple(MODELS),
    )
    physics_rate: float = described(
        1000.0, 'Physics steps per second of sim time, Hz.', minimum=1.0, maximum=100000.0, read_only=True
    )  # Hz
    publish_rate: float = described(
        250.0, 'State messages per second of sim time, Hz; must divide physics_rate.', minimum=0.1,
        maximum=100000.0, read_only=True,
    )  # Hz
    lockstep: bool = described(
        False, 'Own /clock and wait, after each publish period, for the command stamped with that state.',
        read_only=True,
    )
    real_time_factor: float = described(
        1.0, 'Free-running pace: sim seconds per wall-clock second.', minimum=0.01, maximum=1000.0
    )
    command_timeout: float = described(
        0.5, 'Free-running failsafe: sim seconds without a valid command before the motors spin down; 0 = never.',
        minimum=0.0, maximum=3600.0,
    )  # s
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
    lockstep_follow: bool = described(
        False, 'Lockstep: queue commands stamped ahead of the state instead of refusing them, for a shadow '
        'vehicle fed by another vehicle\'s controller.', read_only=True,
    )
    publish_clock: bool = described(
        True, 'Publish /clock; turn off for a second vehicle whose clock another node owns.', read_only=True
    )
    lockstep_republish_period: float = described(
        0.05, 'Lockstep: wall-clock interval at which the awaited state is sent again, s.', minimum=0.001,
        maximum=10.0,
    )  # s
    paused: bool = described(
        False, 'Hold sim time: no steps, commands kept for when it resumes; in lockstep the awaited state is '
        'still republished. Start paused to let every subscriber join before t = 0 moves.',
    )
    lockstep_busy_wait: float = described(
        0.0, 'Lockstep: wall time the node polls for the awaited command before it sleeps, s; 0.002 burns a core '
        'to save the wake-up of every round trip (0 = sleep at once).', minimum=0.0, maximum=0.1,
    )  # s
    lockstep_warn_after: float = described(
        2.0, 'Lockstep: wall-clock wait for a command after which a (throttled) warning is logged, s.',
        minimum=0.01, maximum=3600.0,
    )  # s

    def __post_init__(self) -> None:
        object.__setattr__(self, 'initial_position', tuple(float(v) for v in self.initial_position))
        if self.attitude_representation not in MODELS:
            raise ValueError(
                f'attitude_representation must be one of {sorted(MODELS)}, got {self.attitude_representation!r}'
            )
        frame_convention(self.frame_convention)  # raises naming frame_convention
        for name in ('physics_rate', 'publish_rate', 'real_time_factor', 'lockstep_republish_period',
                     'lockstep_warn_after'):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0.0):
                raise ValueError(f'{name} must be a positive finite number, got {value!r}')
        if not (math.isfinite(self.lockstep_busy_wait) and 0.0 <= self.lockstep_busy_wait <= 0.1):
            raise ValueError(f'lockstep_busy_wait must be between 0 and 0.1 s, got {self.lockstep_busy_wait!r}')
        if not (math.isfinite(self.command_timeout) and self.command_timeout >= 0.0):
            raise ValueError(f'command_timeout must be a finite number >= 0, got {self.command_timeout!r}')
        if self.publish_rate > self.physics_rate:
            raise ValueError(f'publish_rate ({self.publish_rate}) must not exceed physics_rate ({self.physics_rate})')
        ratio = self.physics_rate / self.publish_rate
        if abs(ratio - round(ratio)) > _RATE_TOLERANCE * ratio:
            raise ValueError(
                f'publish_rate ({self.publish_rate} Hz) must divide physics_rate ({self.physics_rate} Hz) '
                f'into a whole number of steps'
            )
        if len(self.initial_position) != 3 or not all(math.isfinite(v) for v in self.initial_position):
            raise ValueError(f'initial_position must be three finite numbers, got {self.initial_position!r}')
        if not math.isfinite(self.initial_yaw):
            raise ValueError(f'initial_yaw must be finite, got {self.initial_yaw!r}')

    @property
    def steps_per_publish(self) -> int:
        return round(self.physics_rate / self.publish_rate)

    @property
    def dt(self) -> float:
        """Physics step, s."""
        return 1.0 / self.physics_rate


class Rejection(enum.Enum):
    """Why a command message was not used. The value is its counter name in /diagnostics."""

    NON_FINITE = 'rejected_non_finite'
    WRONG_LENGTH = 'rejected_wrong_length'
    UNKNOWN_NAME = 'rejected_unknown_rotor_name'
    STALE_STAMP = 'rejected_stale_stamp'
    FUTURE_STAMP = 'rejected_future_stamp'
    DUPLICATE_STAMP = 'duplicate_answer'
    QUEUED = 'queued_future_command'  # lockstep_follow: kept for when its state comes


@dataclass(frozen=True)
class CommandVerdict:
    """The outcome of one command message."""

    accepted: bool
    rejection: Rejection | None = None
    detail: str = ''
    clamped: bool = False  # accepted, but some speeds were outside [0, max_rotor_speed]


class Simulator:
    """One vehicle's model, state, sim clock and command handling."""

    def __init__(self, vehicle: VehicleParameters, simulation: SimulationParameters) -> None:
        self.vehicle = vehicle
        self.simulation = simulation
        self.frames: FrameConvention = frame_convention(simulation.frame_convention, simulation.frame_prefix)
        self.model: MultirotorModel = make_model(simulation.attitude_representation, vehicle)
        start = self.frames.position_to_core(simulation.initial_position)
        # An airborne start is trimmed: rotors at hover speed, so a hover command holds it.
        airborne = start[2] < 0.0
        self.state: VehicleState = self.model.initial_state(
            position=start, quaternion=yaw_quaternion(self.frames.yaw_to_core(simulation.initial_yaw)),
            rotor_speeds=[vehicle.hover_rotor_speed if airborne else 0.0] * vehicle.rotor_count,
        )
        self.step_index = 0
        self.command: tuple[float, ...] = (0.0,) * vehicle.rotor_count
        self.counters: Counter[str] = Counter()
        self.failsafe_active = True  # motors stay at zero until the first valid command
        self._last_command_step: int | None = None
        self.halted_reason = ''  # set when the model cannot go on (Euler gimbal lock)
        self._ns_per_step = Fraction(10**9) / Fraction(simulation.physics_rate)
        self.future_commands: dict[int, tuple[list[str], list[float]]] = {}  # lockstep_follow queue, by stamp
        self.answered = False  # lockstep: the current state's command has been taken

    @property
    def ready_to_step(self) -> bool:
        """Lockstep: the current state is answered and time is not held."""
        return self.answered and not self.simulation.paused

    def take_queued(self) -> tuple[list[str], list[float]] | None:
        """The queued command for the current state, if one came early (lockstep_follow)."""
        for stamp in [s for s in self.future_commands if s < self.time_ns]:
            del self.future_commands[stamp]  # answers to states this vehicle has passed
        return self.future_commands.pop(self.time_ns, None)

    # -- time -----------------------------------------------------------------------------

    @property
    def time_ns(self) -> int:
        """Sim time of the current state, exact integer nanoseconds."""
        return self.ns_at(self.step_index)

    def ns_at(self, step_index: int) -> int:
        return int(step_index * self._ns_per_step)

    @property
    def period_ns(self) -> int:
        """Sim time between two published states, ns."""
        return self.ns_at(self.simulation.steps_per_publish)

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
                detail = f'names {list(names)!r}' + (f' (unknown {unknown})' if unknown else '')
                return CommandVerdict(False, Rejection.UNKNOWN_NAME, detail + f', expected {list(rotor_names)}'), ()
            by_name = dict(zip(names, speeds))
            ordered = [by_name[n] for n in rotor_names]
        if not all(math.isfinite(v) for v in ordered):
            return CommandVerdict(False, Rejection.NON_FINITE, f'velocities {ordered!r}'), ()
        clamped = self.model.clamp_command(ordered)
        return CommandVerdict(True, clamped=clamped != tuple(float(v) for v in ordered)), clamped

    def submit(self, names: Sequence[str], speeds: Sequence[float], stamp_ns: int | None = None) -> CommandVerdict:
        """Take a command. In lockstep, only one stamped with the current state's time counts."""
        if self.simulation.lockstep:
            if (self.simulation.lockstep_follow and stamp_ns is not None and stamp_ns > self.time_ns
                    and len(self.future_commands) < MAX_FUTURE_COMMANDS):
                self.future_commands.setdefault(stamp_ns, (list(names), list(speeds)))
                self.counters['queued_future_commands'] += 1
                return CommandVerdict(False, Rejection.QUEUED, f'stamp {stamp_ns} ns queued')
            if stamp_ns is None or stamp_ns != self.time_ns or self.answered:
                verdict = self._stamp_rejection(stamp_ns)
                self.counters[verdict.rejection.value] += 1
                return verdict
        verdict, command = self.check_command(names, speeds)
        if not verdict.accepted:
            self.counters[verdict.rejection.value] += 1
            return verdict
        if verdict.clamped:
            self.counters['clamped_speeds'] += 1
        self.counters['commands_accepted'] += 1
        self.command = command
        self._last_command_step = self.step_index
        self.answered = self.simulation.lockstep
        if self.failsafe_active:
            self.failsafe_active = False
        return verdict

    def _stamp_rejection(self, stamp_ns: int | None) -> CommandVerdict:
        now = self.time_ns
        if stamp_ns is not None and (stamp_ns == now - self.period_ns or (stamp_ns == now and self.answered)):
            return CommandVerdict(False, Rejection.DUPLICATE_STAMP, f'stamp {stamp_ns} ns was already answered')
        if stamp_ns is not None and stamp_ns > now:
            return CommandVerdict(False, Rejection.FUTURE_STAMP, f'stamp {stamp_ns} ns is ahead of the state {now} ns')
        return CommandVerdict(False, Rejection.STALE_STAMP, f'stamp {stamp_ns} ns, awaiting {now} ns')

    # -- stepping -------------------------------------------------------------------------

    def advance(self, steps: int) -> None:
        """Integrate `steps` physics steps with the current command (and the failsafe)."""
        dt = self.simulation.dt
        timeout_steps = self.simulation.command_timeout * self.simulation.physics_rate
        free_running = not self.simulation.lockstep
        self.answered = False
        for _ in range(steps):
            command = (0.0,) * self.vehicle.rotor_count if self.failsafe_active else self.command
            if not self.halted_reason:
                try:
                    self.state = self.model.step(self.state, command, dt)
                except (GimbalLockError, NonFiniteStateError) as error:
                    # The state stays at the last good values; time goes on so clients never stall.
                    self.halted_reason = str(error)
                    self.counters['model_halted'] += 1
            self.step_index += 1
            if (free_running and timeout_steps > 0.0 and not self.failsafe_active
                    and self._last_command_step is not None
                    and self.step_index - self._last_command_step >= timeout_steps):
                self.failsafe_active = True
                self.counters['failsafe_events'] += 1

    def reconfigure(self, vehicle: VehicleParameters, simulation: SimulationParameters) -> None:
        """Apply run-time parameter changes, carrying the state across a model change."""
        if vehicle.rotor_count != self.vehicle.rotor_count:
            raise ValueError('the number of rotors cannot change while the node runs')
        model = make_model(simulation.attitude_representation, vehicle)
        old = self.model
        state = model.initial_state(
            position=self.state.position, quaternion=old.quaternion(self.state), velocity=self.state.velocity,
            angular_velocity=self.state.angular_velocity, rotor_speeds=self.state.rotor_speeds,
        )
        self.vehicle, self.simulation, self.model, self.state = vehicle, simulation, model, state
        self.command = model.clamp_command(self.command)
        self.halted_reason = ''
