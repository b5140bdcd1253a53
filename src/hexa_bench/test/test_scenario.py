"""Scenario files are checked, every field typed and in range, before anything starts; each
error names the file, the line and the key."""

import math

import pytest

from hexa_bench.bringup.scenario import MAX_VEHICLES, ScenarioError, load

GOOD = 'duration: 5.0\nmode: position\nsetpoints:\n  - {t: 0.0, position: [0.0, 0.0, 1.0]}\n'


@pytest.mark.parametrize('content, line, words', [
    (GOOD.replace('t: 0.0', 't: 1.0e+300'), 4, 't must be in [0, duration = 5]'),
    (GOOD.replace('t: 0.0', 't: 3000000000.0'), 4, 't must be in [0, duration'),
    (GOOD + '  - {t: 6.0, position: [0.0, 0.0, 2.0]}\n', 5, 'never be flown'),
    (GOOD.replace('[0.0, 0.0, 1.0]', '[0.0, 1.0e+9, 1.0]'), 4, 'position must be within'),
    (GOOD + 'study: {max_n: lots}\n', 5, 'max_n must be a number'),
    (GOOD + 'study: {repeats: 2.5}\n', 5, 'repeats must be a whole number'),
    (GOOD + 'study: {count: 1}\n', 5, 'count must be a whole number in [2, 50]'),
    (GOOD + 'euler_shadow: "false"\n', 5, 'euler_shadow must be true or false'),
    ('duration: 3.0\nmode: attitude\nsetpoints:\n  - {t: 1.0, altitude: 5.0, flip_duration: 2.5}\n', 4,
     'the flip would end at 3.5 s'),
    (GOOD + 'faults:\n  - {t: 2.0, rotor: 1, kind: stop}\n  - {t: 9.0, rotor: 2, kind: stop}\n', 7,
     'fault time t must be in (0, duration = 5)'),
    (GOOD + 'faults:\n  - {t: 2.0, rotor: 0, kind: stop}\n', 6, 'rotor must be a rotor number'),
    (GOOD + 'faults:\n  - {t: 2.0, rotor: 1, kind: melt}\n', 6, "kind must be one of ['stop', 'efficiency']"),
    (GOOD + 'faults:\n  - {t: 2.0, rotor: 1, kind: efficiency, value: 1.5}\n', 6, 'value in [0, 1]'),
    (GOOD + 'faults:\n  - {t: 2.0, rotor: 1, kind: stop, value: 0.5}\n', 6, 'a stop takes no value'),
    (GOOD + 'faults: {t: 2.0}\n', 5, 'faults must be a list'),
    (GOOD + 'vehicle: ../etc/passwd\n', 5, 'vehicle must be a file name'),
    (GOOD + 'wind: {mean: [1.0, 2.0]}\n', 5, 'wind: mean must be a list of three numbers'),
    (GOOD + 'trajectory: {figure_eight: {t: 1.0, half_width: 2.0, speed: 2.0}}\n', 5, 'past duration = 5 s'),
    (GOOD + 'trajectory: {figure_eight: {t: 0.0, half_width: 2.0, speed: 90.0}}\n', 5, 'must be within ±20'),
    (GOOD + 'trajectory: {figure_eight: {t: 0.0, half_width: 0.5, speed: 1.0}, feed_forward: 1}\n', 5,
     'feed_forward must be true or false'),
    (GOOD + 'trajectory: {circle: {t: 0.0}}\n', 5, 'trajectory must be a mapping with figure_eight'),
    (GOOD + 'controller: mine\n', 5, "controller must be one of ['hexa', 'external']"),
    (GOOD + 'sensors: {gps: default}\n', 5, "sensors must be a mapping of ['imu', 'odometry', 'seed']; unknown 'gps'"),
    (GOOD + 'sensors: {imu: {gyro: 1.0}}\n', 5, 'sensors: imu must be default, none or a mapping of'),
    (GOOD + 'sensors: {seed: -1}\n', 5, 'sensors: seed must be a whole number'),
    (GOOD + 'sensors: {odometry: {delay_steps: 6}}\n', 5, 'must be a whole number of publish periods'),
    (GOOD + 'sensors: {imu: {gyroscope_noise_density: 50.0}}\n', 5, 'imu_gyroscope_noise_density'),
    (GOOD.replace('position\n', 'attitude\n').replace('position: [0.0, 0.0, 1.0]', 'attitude_deg: [0, 0, 0]')
     + 'trajectory: {figure_eight: {t: 0.0, half_width: 0.5, speed: 1.0}}\n', 5, 'flown in position mode'),
    (GOOD + 'wind: {mean: [100.0, 0.0, 0.0]}\n', 5, 'wind: mean must be within ±60 m/s'),
    (GOOD + 'wind: {turbulence: gale}\n', 5, 'wind: turbulence must be light, moderate, severe or W20'),
    (GOOD + 'wind: {turbulence: 500.0}\n', 5, 'wind_turbulence'),
    (GOOD + 'wind: {turbulence: .nan}\n', 5, 'wind: turbulence must be'),
    (GOOD + 'wind: {seed: -3}\n', 5, 'wind: seed must be a whole number'),
    (GOOD + 'wind: {speed: 3}\n', 5, "unknown 'speed'"),
    (GOOD + 'wind: {gusts: [{t: 9.0, amplitude: [1.0, 0.0, 0.0], length: 5.0}]}\n', 5, 'within the flight'),
    (GOOD + 'wind: {gusts: [{t: 1.0, amplitude: [1.0, 0.0, 0.0]}]}\n', 5, 'with t, amplitude and length'),
    (GOOD + 'wind: {gusts: [{t: 1.0, amplitude: [1.0, 0.0, 0.0], length: 0.0}]}\n', 5, 'a gust length'),
    (GOOD + 'wind: {airspeed_floor: 0.0}\n', 5, 'wind_airspeed_floor'),
    (GOOD + 'start: {position: [0.0, 0.0, -1.0]}\n', 5, 'start: position z must be 0 (on the ground) or above'),
    (GOOD + 'start: {position: [0.0, .inf, 1.0]}\n', 5, 'start: position must be a finite number'),
    (GOOD + 'start: {height: 2.0}\n', 5, "start must be a mapping of ['position', 'yaw_deg']"),
    (GOOD + 'start: {yaw_deg: 400.0}\n', 5, 'start: yaw_deg must be within ±360 deg'),
])
def test_a_bad_field_is_named_with_its_file_and_line(tmp_path, content, line, words):
    path = tmp_path / 'bad.yaml'
    path.write_text(content)
    with pytest.raises(ScenarioError) as raised:
        load(path)
    message = str(raised.value)
    assert message.startswith(f'{path}: line {line}:') and words in message, message


def test_a_wind_becomes_the_worlds_wind_parameters_and_none_keeps_the_air_still(tmp_path):
    path = tmp_path / 'windy.yaml'
    path.write_text(GOOD + 'wind:\n  mean: [3, 0, 0]\n  turbulence: light\n  seed: 7\n'
                           '  gusts: [{t: 1.0, amplitude: [0, 4, 0], length: 8, hold: 2}]\n')
    wind = load(path).wind
    assert wind == {'wind': True, 'wind_mean': [3.0, 0.0, 0.0], 'wind_turbulence': pytest.approx(7.71666),
                    'wind_seed': 7, 'wind_gusts': [1.0, 0.0, 4.0, 0.0, 8.0, 2.0]}
    path.write_text(GOOD + 'wind: {}\n')
    assert load(path).wind == {'wind': True, 'wind_mean': [0.0, 0.0, 0.0], 'wind_turbulence': 0.0, 'wind_seed': 0,
                               'wind_gusts': []}  # the air modelled, and still
    path.write_text(GOOD)
    assert load(path).wind == {}


def test_a_good_file_loads(tmp_path):
    path = tmp_path / 'good.yaml'
    path.write_text(GOOD + 'study: {max_n: 1000, repeats: 1, count: 2}\neuler_shadow: true\n')
    scenario = load(path)
    assert scenario.euler_shadow and scenario.study == {'enabled': True, 'max_n': 1000, 'repeats': 1, 'count': 2}


def test_faults_come_sorted_and_turn_into_the_vehicle_parameters(tmp_path):
    from hexa_bench.bringup.faults import check_rotors, fault_parameters, fault_times

    path = tmp_path / 'faults.yaml'
    path.write_text(GOOD + 'vehicle: firefly_ppnnpn.yaml\nfaults:\n'
                    '  - {t: 3.0, rotor: 4, kind: efficiency, value: 0.5}\n'
                    '  - {t: 1.0, rotor: 2, kind: stop}\n  - {t: 3.0, rotor: 6, kind: stop}\n')
    scenario = load(path)
    assert scenario.vehicles == ('firefly_ppnnpn.yaml',) and fault_times(scenario.faults) == [1.0, 3.0]
    assert fault_parameters(scenario.faults, 6, 1.0) == {
        'rotor_failed': [False, True, False, False, False, False], 'rotor_efficiency': [1.0] * 6}
    assert fault_parameters(scenario.faults, 6, 3.0) == {
        'rotor_failed': [False, True, False, False, False, True], 'rotor_efficiency': [1.0, 1.0, 1.0, 0.5, 1.0, 1.0]}
    with pytest.raises(ValueError, match='rotor 6 at t = 3 s: the vehicle has rotors 1-4'):
        check_rotors(scenario.faults, 4)


def test_a_list_of_vehicle_files_flies_one_vehicle_each(tmp_path):
    path = tmp_path / 'pair.yaml'
    path.write_text(GOOD + 'vehicle: [firefly.yaml, firefly_ppnnpn.yaml]\n')
    scenario = load(path)
    assert [scenario.vehicle_file(k) for k in range(2)] == ['firefly.yaml', 'firefly_ppnnpn.yaml']
    assert scenario.vehicle_count(None) == 2 and scenario.vehicle_count(2) == 2
    with pytest.raises(ScenarioError, match='lists 2 vehicle files, one per vehicle, so it flies 2 vehicles, not '
                                            '--vehicles 3'):
        scenario.vehicle_count(3)
    (tmp_path / 'one.yaml').write_text(GOOD)
    single = load(tmp_path / 'one.yaml')
    assert single.vehicle_count(None) == 1 and single.vehicle_count(4) == 4 and single.vehicle_file(3) == 'firefly.yaml'
    path.write_text(GOOD + 'vehicle: []\n')
    with pytest.raises(ScenarioError, match='or a list of them'):
        load(path)
    for absurd in (0, MAX_VEHICLES + 1, 10**9):
        with pytest.raises(ScenarioError, match=f'--vehicles must be between 1 and {MAX_VEHICLES}, got {absurd}'):
            single.vehicle_count(absurd)
    assert single.vehicle_count(MAX_VEHICLES) == MAX_VEHICLES
    path.write_text(GOOD + f'vehicle: [{", ".join(["firefly.yaml"] * (MAX_VEHICLES + 1))}]\n')
    with pytest.raises(ScenarioError, match=f'lists {MAX_VEHICLES + 1} vehicle files; a run flies {MAX_VEHICLES}'):
        load(path)


def _firefly_text():
    from hexa_bench.bringup.graph import share

    return share('hexa_common', 'config', 'firefly.yaml').read_text()


@pytest.mark.parametrize('name, text, words', [
    ('nowhere.yaml', None, 'nowhere.yaml: no such vehicle file (installed: firefly.yaml'),
    ('broken.yaml', '/**:\n  ros__parameters:\n    mass: [1.5\n', 'cannot be read as YAML'),
    ('flat.yaml', 'mass: 1.5\n', "expected a ROS 2 parameter file with a '/**: ros__parameters:' section"),
    ('heavy.yaml', 'mass: 1.5 ', 'mass must be in (0, ], got -1.5'),
    ('typo.yaml', 'mass: 1.5 ', "'mas' is not a vehicle figure"),
    ('sticky.yaml', 'linear_drag: 0.0 ', 'linear_drag: the vehicle has a mode at -6.667e+04'),
    ('needle.yaml', 'inertia: [0.0347563, 0.0458929, 0.0977]', 'inertia (against rotor_inertia): the vehicle has'),
])
def test_a_vehicle_file_that_cannot_fly_is_refused_naming_the_scenario_the_key_and_the_file(
        tmp_path, monkeypatch, name, text, words):
    from hexa_bench.bringup import graph

    config = tmp_path / 'config'
    config.mkdir()
    (config / 'firefly.yaml').write_text(_firefly_text())
    replacements = {'heavy.yaml': 'mass: -1.5 ', 'typo.yaml': 'mas: 1.5 ', 'sticky.yaml': 'linear_drag: 1.0e+5 ',
                    'needle.yaml': 'inertia: [1.0e-9, 0.05, 0.05]'}
    if text is not None:
        content = _firefly_text().replace(text, replacements[name]) if name in replacements else text
        assert name not in replacements or content != _firefly_text()
        (config / name).write_text(content)
    monkeypatch.setattr(graph, 'vehicle_path', lambda file_name: config / file_name)
    path = tmp_path / 'scenario.yaml'
    path.write_text(GOOD + f'vehicle: [firefly.yaml, {name}]\n')
    with pytest.raises(ScenarioError) as raised:
        graph.check_flight(load(path), 2)
    message = str(raised.value)
    assert message.startswith(f"{path}: line 5: vehicle '{name}': {config / name}: ") and words in message, message
    assert '\n' not in message


def test_a_fault_on_a_rotor_the_vehicle_lacks_is_refused_at_its_line(tmp_path):
    from hexa_bench.bringup.graph import check_flight

    path = tmp_path / 'nine.yaml'
    path.write_text(GOOD + 'faults:\n  - {t: 1.0, rotor: 2, kind: stop}\n  - {t: 2.0, rotor: 9, kind: stop}\n')
    with pytest.raises(ScenarioError) as raised:
        check_flight(load(path), 1)
    assert str(raised.value) == (f'{path}: line 7: faults: rotor 9 at t = 2 s: the vehicle has rotors 1-6 '
                                 '(firefly.yaml)')


def test_a_figure_eight_is_flown_about_the_setpoint_in_force_at_its_start(tmp_path):
    import math

    path = tmp_path / 'eight.yaml'
    path.write_text('duration: 30.0\nmode: position\nsetpoints:\n  - {t: 0.0, position: [0.0, 0.0, 2.0]}\n'
                    '  - {t: 1.0, position: [1.0, 0.0, 3.0], yaw_deg: 90}\n'
                    'trajectory: {figure_eight: {t: 2.0, half_width: 1.5, speed: 1.0}}\n')
    reference = load(path).trajectory
    assert reference.t == 2.0 and reference.end == 2.0 + reference.trajectory.duration < 30.0
    first = reference.trajectory.points[0]
    assert first.position == (1.0, 0.0, 3.0) and first.yaw == math.radians(90)
    assert reference.trajectory.feeds_forward and 'figure-eight' in reference.description


def test_sensors_become_the_worlds_sensor_parameters_and_none_keeps_the_truth(tmp_path):
    path = tmp_path / 'measured.yaml'
    path.write_text(GOOD + 'sensors: {imu: none, odometry: {delay_steps: 8}, seed: 5}\n')
    sensors = load(path).sensors
    assert sensors['sensors'] is True and sensors['sensor_seed'] == 5 and sensors['odometry_delay_steps'] == 8
    assert sensors['imu_gyroscope_noise_density'] == sensors['imu_accelerometer_turn_on_bias_sigma'] == 0.0
    plain = tmp_path / 'plain.yaml'
    plain.write_text(GOOD)
    assert load(plain).sensors == {}


def test_the_controller_key_takes_hexa_or_external_and_the_old_name_ours(tmp_path):
    for given, meant in (('hexa', 'hexa'), ('external', 'external'), ('ours', 'hexa')):
        path = tmp_path / f'{given}.yaml'
        path.write_text(GOOD + f'controller: {given}\n')
        assert load(path).controller == meant
    plain = tmp_path / 'plain.yaml'
    plain.write_text(GOOD)
    assert load(plain).controller == 'hexa'


def test_a_start_puts_vehicle_one_there_the_others_in_a_row_from_it_facing_its_heading(tmp_path):
    from hexa_bench.bringup.graph import SPACING, flown_vehicles, world_launch

    path = tmp_path / 'start.yaml'
    path.write_text(GOOD + 'start: {position: [1.5, -2.0, 3.0], yaw_deg: 90.0}\n')
    scenario = load(path)
    flown = flown_vehicles(scenario, 2)
    assert [v.start for v in flown] == [(1.5, -2.0, 3.0), (1.5 + SPACING, -2.0, 3.0)]
    assert [v.yaw for v in flown] == [math.radians(90.0)] * 2
    sections = world_launch(flown, True, 0.0, 5.0).sections
    assert sections['/hexa2/hexa_dynamics']['initial_position'] == [1.5 + SPACING, -2.0, 3.0]
    assert sections['/hexa2/hexa_dynamics']['initial_yaw'] == math.radians(90.0)
    path.write_text(GOOD)  # without the key: on the ground in a row from the origin, facing east, as ever
    flown = flown_vehicles(load(path), 2)
    assert [v.start for v in flown] == [(0.0, 0.0, 0.0), (SPACING, 0.0, 0.0)]
    assert 'initial_yaw' not in world_launch(flown, True, 0.0, 5.0).sections['/hexa1/hexa_dynamics']
