"""The parameter tables in docs/ are the output of the command they name."""

import pathlib
import re

from hexa_dynamics.ros.parameter_table import load, markdown_table

DOCS = pathlib.Path(__file__).resolve().parents[1] / 'docs'
TABLES = {
    'hexa_dynamics': ('dynamics_node.md', ['hexa_dynamics.physics.params:VehicleParameters',
                                            'hexa_dynamics.physics.simulation:VehicleSetup',
                                            'hexa_dynamics.physics.world_parameters:WorldParameters',
                                            'hexa_dynamics.ros.node_main:SpinParameters']),
    'hexa_control': ('controller_node.md', ['hexa_control.control.controller:ControllerGains',
                                            'hexa_control.node.parameters:ControlNodeParameters',
                                            'hexa_control.control.fault_detection:FailureDetection',
                                            'hexa_dynamics.ros.node_main:SpinParameters']),
    'hexa_bench': ('bench_node.md', ['hexa_bench.recording.parameters:BenchParameters',
                                     'hexa_dynamics.ros.node_main:SpinParameters']),
}


def test_parameter_tables_match_the_code():
    for key, (document, specs) in TABLES.items():
        text = (DOCS / document).read_text()
        match = re.search(rf'<!-- parameter-table:{key} -->\n(.*?)\n<!-- /parameter-table -->', text, re.S)
        assert match, f'{document} has no parameter table for {key}'
        assert match.group(1) == markdown_table([load(spec) for spec in specs]), (
            f'{document} is stale: regenerate with python -m hexa_dynamics.ros.parameter_table {" ".join(specs)}')
