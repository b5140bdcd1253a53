"""A start-up wait that runs out names every node still missing and what it did not do, and
the time allowed grows with the number of vehicles."""

import pytest

from hexa_bench.bringup.scenario import Scenario
from hexa_bench.bringup.startup_waits import StartupWaits, startup_timeout
from hexa_bench.bringup.suite import Suite


class _SilentGraph:
    """A probe whose every wait runs out, as on a graph that never connects."""

    def spin_until(self, condition, timeout, what, watch=()):
        assert not condition()
        raise TimeoutError(f'no {what} within {timeout} s')


def test_a_start_up_timeout_names_the_nodes_and_the_wait(tmp_path):
    waits = StartupWaits(_SilentGraph(), 3, [])
    missing = ['hexa2_controller', 'hexa3_controller']
    with pytest.raises(TimeoutError) as raised:
        waits.until(lambda: missing, 'to subscribe to its setpoint topic')
    message = str(raised.value)
    assert message.startswith('hexa2_controller, hexa3_controller: no answer to subscribe to its setpoint topic')
    assert f'within {startup_timeout(3):g} s' in message and '3 vehicle(s)' in message


def test_the_start_up_timeout_grows_with_the_vehicles():
    assert startup_timeout(16) > startup_timeout(4) > startup_timeout(1)


class _HalfControlledGraph(_SilentGraph):
    """/hexa1 has a controller (a command publisher and a setpoint subscriber), /hexa2 and /hexa3 none."""

    class node:  # noqa: N801 - stands in for the probe's rclpy node
        @staticmethod
        def count_publishers(topic):
            return int(topic == '/hexa1/command/motor_speed')


class _Setpoint:
    def __init__(self, subscribers):
        self.subscribers = subscribers

    def get_subscription_count(self):
        return self.subscribers


def test_an_external_run_names_the_vehicles_nobody_controls_and_says_what_each_needs(tmp_path, capsys):
    scenario = Scenario('brief', 'a test', 1.0, 'position', (), False, controller='external')
    suite = Suite(scenario, 0, tmp_path, vehicles=3)
    suite.rotor_counts = {f'/hexa{k}': 6 for k in (1, 2, 3)}
    suite.waits = StartupWaits(_HalfControlledGraph(), 3, [])
    with pytest.raises(TimeoutError) as raised:
        suite._wait_for_external_controllers([_Setpoint(1), _Setpoint(1), _Setpoint(0)])
    message = str(raised.value)
    assert message.startswith('nobody controls /hexa2, /hexa3: no publisher of command/motor_speed')
    assert f'within {startup_timeout(3):g} s' in message
    said = capsys.readouterr().out
    assert said.count('--controller external: for /hexa') == 3
    assert ('read /hexa2/odom (nav_msgs/msg/Odometry) and /hexa2/setpoint' in said
            and 'on /hexa2/command/motor_speed (sensor_msgs/msg/JointState, reliable: velocity = 6 rotor' in said)


def test_in_moving_air_the_bench_must_hold_each_vehicles_wind_as_it_holds_its_states():
    from hexa_bench.bringup.scenario import FlownVehicle
    from hexa_bench.bringup.watch import RunWatch

    flown = [FlownVehicle('/hexa1', (0.0, 0.0, 0.0))]
    for wind, expected_wind in ((False, None), (True, 401)):
        watch = RunWatch(flown, 1.6, wind=wind)
        watch.world_counts = {'/hexa1': {'states_published': '401', 'command_stamps_accepted': '401'}}
        expected = watch.expected_counts()
        assert expected['/hexa1/odom'] == 401 and expected.get('/hexa1/wind') == expected_wind


def test_the_world_waits_for_the_bench_to_be_matched_to_each_controller():
    """What the bench last said on /diagnostics decides: a controller it is not matched to is named."""
    from hexa_bench.bringup.scenario import FlownVehicle
    from hexa_bench.bringup.watch import RunWatch
    from hexa_common.ros.diagnostics import diagnostics_msg

    flown = [FlownVehicle('/hexa1', (0.0, 0.0, 0.0)), FlownVehicle('/hexa2', (1.0, 0.0, 0.0)),
             FlownVehicle('/hexa1_euler', (0.0, 0.0, 0.0), own_commands=False)]
    watch = RunWatch(flown, 1.0)
    assert watch.unheard_controllers() == ['/hexa1/command/motor_speed', '/hexa2/command/motor_speed']
    values = {'publishers /hexa1/command/motor_speed': 1, 'publishers /hexa2/command/motor_speed': 0,
              'publishers /hexa1_euler/command/motor_speed': 0, 'messages /hexa1/odom': 3}
    watch.on_diagnostics(diagnostics_msg(0, '/hexa_bench: recorder', '/', b'\x00', 'recording', values=values))
    assert watch.unheard_controllers() == ['/hexa2/command/motor_speed']  # the shadow has no controller of its own
    assert watch.bench_counts == {'/hexa1/odom': 3}


def test_the_worlds_status_moves_the_sim_time_on_when_its_last_clock_is_missed():
    """A world holding still sends its last /clock once; its twice-a-second status says the same time."""
    from hexa_bench.bringup.scenario import FlownVehicle
    from hexa_bench.bringup.watch import WORLD_STATUS, RunWatch
    from hexa_common.ros.diagnostics import diagnostics_msg

    watch = RunWatch([FlownVehicle('/hexa1', (0.0, 0.0, 0.0))], 4.0)
    assert watch.sim_time == 0.0
    watch.on_diagnostics(diagnostics_msg(0, WORLD_STATUS, '/', b'\x00', 'stepping', values={'sim_time': '2.000000000'}))
    assert watch.sim_time == 2.0
    watch.on_diagnostics(diagnostics_msg(0, WORLD_STATUS, '/', b'\x00', 'stepping', values={'sim_time': '1.000000000'}))
    assert watch.sim_time == 2.0  # never back


def test_the_counts_are_taken_once_the_world_has_counted_the_answer_to_its_last_state():
    """The world says `finished` when it publishes its last state; the answer to it can come after."""
    from hexa_bench.bringup.scenario import FlownVehicle
    from hexa_bench.bringup.watch import RunWatch

    flown = [FlownVehicle('/hexa1', (0.0, 0.0, 0.0)), FlownVehicle('/hexa1_euler', (0.0, 0.0, 0.0), own_commands=False)]
    watch = RunWatch(flown, 1.0)
    assert watch.last_answers_counted()  # nothing said yet: nothing to wait for
    shadow = {'states_published': '251', 'command_stamps_accepted': '0'}  # flies /hexa1's commands
    one_short = {'states_published': '251', 'command_stamps_accepted': '250'}
    watch.world_counts = {'/hexa1': one_short, '/hexa1_euler': shadow}
    assert not watch.last_answers_counted()
    watch.world_counts['/hexa1']['command_stamps_accepted'] = '251'
    assert watch.last_answers_counted()
