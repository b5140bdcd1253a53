"""Parameters survive a round trip through the ROS tools: dump every node, start it again from the dump.

`ros2 param dump` (here `testing.parameter_dump`, which writes the same YAML) of each node, fed
back with `--params-file`, starts the same node with the same values; the types are what the
docs say (an empty list is a boolean or double array, never rclpy's 'byte array' guess); a set
of the wrong type is refused and changes nothing; `-p rotor_failed:=[]`, the documented
default, starts the node.
"""

import yaml

from hexa_bench.testing.parameter_dump import described_types, dump

STARTUP = 30.0


def _start_all(start_node, tmp_path, files=None, bench_dir='bench'):
    """The world with one vehicle, its controller and the bench; from the dump files when given."""
    def args(*names):
        return [arg for name in names for arg in ('--params-file', str(files[name]))] if files else []

    world = start_node('hexa_dynamics', 'dynamics_node', ros_args=args('/hexa_dynamics', '/hexa1/hexa_dynamics') or [
        '-p', 'vehicles:=[/hexa1]', '-p', 'lockstep:=true', '-p', 'rotor_failed:=[]', '-p', 'rotor_efficiency:=[]'])
    controller = start_node('hexa_control', 'controller_node', ros_args=['-r', '__ns:=/hexa1', *(
        args('/hexa1/hexa_controller') or ['-p', 'rotor_failed:=[]', '-p', 'use_sim_time:=true'])])
    bench = start_node('hexa_bench', 'bench_node', ros_args=args('/hexa_bench') or [
        '-p', f'output_dir:={tmp_path / bench_dir}', '-p', 'vehicles:=[/hexa1]'])
    return {'/hexa_dynamics': world, '/hexa1/hexa_dynamics': world, '/hexa1/hexa_controller': controller,
            '/hexa_bench': bench}


def _dump_all(probe, nodes):
    for name, process in nodes.items():
        probe.spin_until(lambda name=name: name in probe.node.get_fully_qualified_node_names(), STARTUP,
                         f'{name} to come up', watch=[process])
    return {name: dump(probe, name) for name in nodes}


def test_a_dump_of_every_node_fed_back_starts_the_same_node_with_the_same_values(probe, start_node, tmp_path):
    nodes = _start_all(start_node, tmp_path)
    first = _dump_all(probe, nodes)
    types = {name: described_types(probe, name) for name in nodes}
    for name in ('/hexa1/hexa_dynamics', '/hexa1/hexa_controller'):
        assert types[name]['rotor_failed'] == 'boolean array' and types[name]['rotor_efficiency'] == 'double array'
        assert yaml.safe_load(first[name])[name]['ros__parameters']['rotor_failed'] == []
    assert types['/hexa_dynamics']['lockstep_recorders'] == 'string array'
    assert types['/hexa_dynamics']['vehicles'] == 'string array' and types['/hexa_bench']['vehicles'] == 'string array'
    # A set of the wrong type is refused, and the parameter keeps its type and value.
    result = probe.set_parameter('/hexa1/hexa_dynamics', 'rotor_failed', [0.5] * 6)
    assert not result.successful and 'type' in result.reason
    assert described_types(probe, '/hexa1/hexa_dynamics')['rotor_failed'] == 'boolean array'
    assert probe.get_parameter('/hexa1/hexa_dynamics', 'rotor_failed') == []
    for process in set(nodes.values()):
        assert process.stop() == 0, process.output[-2000:]
    files = {}
    for name, text in first.items():
        files[name] = tmp_path / f'{name.strip("/").replace("/", "__")}.yaml'
        # The bench refuses to record over a recording: its dump goes to a fresh folder, else unchanged.
        files[name].write_text(text.replace(str(tmp_path / 'bench'), str(tmp_path / 'again'))
                               if name == '/hexa_bench' else text)
    again = _dump_all(probe, _start_all(start_node, tmp_path, files))
    for name in first:
        expected = first[name].replace(str(tmp_path / 'bench'), str(tmp_path / 'again'))
        assert again[name] == expected, f'{name} came back different:\n{again[name]}'
