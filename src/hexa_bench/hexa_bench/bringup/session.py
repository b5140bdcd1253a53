"""The suite as a context manager, for a user's own tests and scripts."""

from __future__ import annotations

import contextlib
import shutil
import tempfile
from collections.abc import Iterator
from pathlib import Path

from hexa_bench.bringup.scenario import CONTROLLER_ALIASES, Scenario
from hexa_bench.bringup.suite import Suite
from hexa_common.ros.domains import private_domain


@contextlib.contextmanager
def running_suite(vehicles: int = 1, mode: str = 'position', output: Path | None = None,
                  euler_shadow: bool = False, keep: bool = False, *, controller: str = 'hexa') -> Iterator[Suite]:
    """The suite in lockstep on a private ROS domain, for a user's own tests; always torn down.

        with running_suite() as suite:
            suite.publish_setpoint((0.0, 0.0, 1.0))
            suite.wait_sim_time(5.0)
            assert abs(suite.latest_odometry().pose.pose.position.z - 1.0) < 0.01

    Its results folder (logs, bag) is removed at the end unless `output` is given or `keep` is set.
    With controller='external' no controller is started: yours must be running (or start within the
    start-up timeout) and publish each vehicle's commands, as `hexa_suite --controller external` says.
    """
    scenario = Scenario('session', 'an interactive session', 3600.0, mode, (), euler_shadow,
                        controller=CONTROLLER_ALIASES.get(controller, controller))
    folder = output or Path(tempfile.mkdtemp(prefix='hexa_suite-'))
    try:
        with private_domain() as domain, Suite(scenario, domain, folder, vehicles=vehicles,
                                               follow_every_vehicle=True) as suite:
            suite.start()
            suite.probe.spin_until(lambda: all(suite.latest.values()), suite.timeout,
                                   'the first odometry of every vehicle', watch=suite.processes)
            yield suite
    finally:
        if output is None and not keep:
            shutil.rmtree(folder, ignore_errors=True)
