"""A start-up wait that runs out names every node still missing and what it did not do, and
the time allowed grows with the number of vehicles."""

import pytest

from hexa_bench.bringup.scenario import Scenario
from hexa_bench.bringup.suite import Suite, startup_timeout


class _SilentGraph:
    """A probe whose every wait runs out, as on a graph that never connects."""

    def spin_until(self, condition, timeout, what, watch=()):
        assert not condition()
        raise TimeoutError(f'no {what} within {timeout} s')


def test_a_start_up_timeout_names_the_nodes_and_the_wait(tmp_path):
    suite = Suite(Scenario('brief', 'a test', 1.0, 'position', (), False), 0, tmp_path, vehicles=3)
    suite.probe = _SilentGraph()
    missing = ['hexa2_controller', 'hexa3_controller']
    with pytest.raises(TimeoutError) as raised:
        suite._wait_naming(lambda: missing, 'to subscribe to its setpoint topic')
    message = str(raised.value)
    assert message.startswith('hexa2_controller, hexa3_controller: no answer to subscribe to its setpoint topic')
    assert f'within {startup_timeout(3):g} s' in message and '3 vehicle(s)' in message


def test_the_start_up_timeout_grows_with_the_vehicles():
    assert startup_timeout(16) > startup_timeout(4) > startup_timeout(1)
