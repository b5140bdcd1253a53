"""Many vehicles on one sim clock, free of ROS.

A `World` owns the clock (`SimClock`: the step index, sim time, and the world's settings, held
once) and advances every `Simulator` on it by the same steps, so all vehicles share one time.
In lockstep it steps past a state only when the lockstep rule (`lockstep`) lets it: every
vehicle has answered and every recorder holds what it must. With `end_time` it stops stepping
there and holds, in either mode. The world owns the air too: with `wind` set, each vehicle flies
in a `WindField` of its own (the world's mean and gusts, its own turbulence stream); and with
`sensors` set, each vehicle's `VehicleSensors` measure it.
"""

from __future__ import annotations

from collections.abc import Mapping

from hexa_common.core.vehicle import VehicleParameters
from hexa_dynamics.physics.lockstep import RecorderGate, recorder_floor_ns
from hexa_dynamics.physics.sim_clock import SimClock
from hexa_dynamics.physics.simulation import Simulator
from hexa_dynamics.physics.vehicle_sensors import VehicleSensors
from hexa_dynamics.physics.vehicle_setup import VehicleSetup
from hexa_dynamics.physics.wind import WindField
from hexa_dynamics.physics.world_parameters import WorldParameters


class World:
    """The vehicles of one process, stepped together on the world's clock."""

    def __init__(self, settings: WorldParameters, vehicles: Mapping[str, Simulator] | None = None,
                 history_depth: int | None = None) -> None:
        """vehicles: simulators made on their own, at step 0 with these settings, that go over to the world's
        clock (or `add` them); history_depth: how many samples each state topic's writer keeps (KEEP_LAST)."""
        self.clock = SimClock(settings)
        self.vehicles: dict[str, Simulator] = {}  # namespace -> simulator, in the order added
        self.recorders = RecorderGate(settings.lockstep_recorders, history_depth)
        for namespace, sim in (vehicles or {}).items():
            sim.join(self.clock)
            self.vehicles[namespace] = sim
            sim.air = self._air(namespace, sim)
            sim.sensors = self._sensors(namespace)

    def add(self, namespace: str, vehicle: VehicleParameters, setup: VehicleSetup) -> Simulator:
        """A new vehicle of this world, on its clock."""
        if self.clock.step_index:
            raise ValueError('vehicles join a world before it steps')
        sim = self.vehicles[namespace] = Simulator(vehicle, setup, clock=self.clock)
        sim.air = self._air(namespace, sim)
        sim.sensors = self._sensors(namespace)
        return sim

    def _air(self, namespace: str, sim: Simulator) -> WindField | None:
        """The vehicle's air; a vehicle flying another's commands (an Euler shadow) flies in that one's air mass:
        the same turbulence stream, so the two models are compared in the same wind."""
        settings = self.settings.wind_settings
        if settings is None:
            return None
        return WindField(settings, sim.setup.command_source or namespace, height=-sim.state.position[2])

    def _sensors(self, namespace: str) -> VehicleSensors | None:
        """The vehicle's IMU and odometry source, while the world measures (None: its outputs are the truth)."""
        noise = self.settings.sensor_settings
        if noise is None:
            return None
        return VehicleSensors(*noise, self.settings.sensor_seed, namespace, 1.0 / self.settings.publish_rate)

    @property
    def settings(self) -> WorldParameters:
        return self.clock.settings

    @property
    def recorded_ns(self) -> dict[str, int]:
        """The newest stamp each lockstep recorder holds (-1: it has said nothing)."""
        return self.recorders.recorded_ns

    @property
    def step_index(self) -> int:
        return self.clock.step_index

    @property
    def time_ns(self) -> int:
        """Sim time of the current state, exact integer nanoseconds."""
        return self.clock.time_ns

    @property
    def period_ns(self) -> int:
        return self.clock.period_ns

    @property
    def end_step(self) -> int | None:
        """The physics step at which the world holds, or None when it never does."""
        if self.settings.end_time <= 0.0:
            return None
        return round(self.settings.end_time * self.settings.physics_rate)

    @property
    def finished(self) -> bool:
        end = self.end_step
        return end is not None and self.step_index >= end

    def steps_to_end(self, steps: int) -> int:
        """How many of `steps` the world may take before it reaches end_time."""
        end = self.end_step
        return steps if end is None else max(0, min(steps, end - self.step_index))

    def acknowledge(self, recorder: str, stamp_ns: int) -> None:
        """A recorder holds every state up to stamp_ns; unknown recorders are ignored."""
        self.recorders.acknowledge(recorder, stamp_ns)

    @property
    def recorder_floor_ns(self) -> int:
        """The oldest stamp a recorder may hold and still let the world step (`lockstep.recorder_floor_ns`)."""
        return recorder_floor_ns(self.time_ns, self.period_ns, self.settings.lockstep_recorder_lag, self.finished)

    def awaiting(self) -> list[str]:
        """Lockstep: what the current state still waits for, e.g. ['/hexa2 command', '/hexa_bench recorded']."""
        if not self.settings.lockstep:
            return []
        waiting = [f'{namespace} command' for namespace, sim in self.vehicles.items() if not sim.answered]
        return waiting + [f'{recorder} recorded' for recorder in self.recorders.behind(self.recorder_floor_ns)]

    @property
    def ready_to_step(self) -> bool:
        """Lockstep: every answer and every recorder is in, the state it leads to may go out (`may_publish`),
        and time is neither held nor at its end."""
        if self.settings.paused or self.finished:
            return False
        return (all(sim.answered for sim in self.vehicles.values())
                and not self.recorders.behind(self.recorder_floor_ns) and self.may_publish)

    def note_published(self) -> None:
        """The current state went out once more on every state topic: a new state, or a republish."""
        self.recorders.note_published(self.time_ns)

    @property
    def may_publish(self) -> bool:
        """Whether one more sample keeps every state a recorder lacks in the writers' history."""
        return self.recorders.may_publish

    def advance(self, steps: int) -> None:
        """Integrate every vehicle `steps` physics steps, then move the clock on."""
        if not self.vehicles:
            raise ValueError('a world needs at least one vehicle')
        for sim in self.vehicles.values():
            sim.integrate(steps)
        self.clock.step_index += steps

    def reconfigure(self, settings: WorldParameters) -> None:
        """New world-wide settings (the read-only ones cannot change while the node runs): every vehicle
        reads them from the clock. New wind settings give every vehicle a new field (its turbulence stream
        starts again from the seed), new sensor settings new sensors."""
        old, old_sensors = self.settings.wind_settings, (self.settings.sensor_settings, self.settings.sensor_seed)
        self.clock.settings = settings
        if settings.wind_settings != old:
            for namespace, sim in self.vehicles.items():
                sim.air = self._air(namespace, sim)
        if (settings.sensor_settings, settings.sensor_seed) != old_sensors:
            for namespace, sim in self.vehicles.items():
                sim.sensors = self._sensors(namespace)
