"""The parameter tables in docs/ are the output of the command they name."""

import pathlib
import re

import pytest

from hexa_common.core.parameter_spec import parameter_fields
from hexa_common.core.parameter_table import load, markdown_table

DOCS = pathlib.Path(__file__).resolve().parents[1] / 'docs'
TABLES = {
    'hexa_dynamics': ('dynamics_node.md', ['hexa_common.core.vehicle:VehicleParameters',
                                            'hexa_dynamics.physics.vehicle_setup:VehicleSetup',
                                            'hexa_dynamics.physics.world_parameters:WorldParameters',
                                            'hexa_common.ros.node_main:SpinParameters']),
    'hexa_control': ('controller_node.md', ['hexa_control.control.controller:ControllerGains',
                                            'hexa_control.node.parameters:ControlNodeParameters',
                                            'hexa_control.control.fault_detection:FailureDetection',
                                            'hexa_common.ros.node_main:SpinParameters']),
    'hexa_bench': ('bench_node.md', ['hexa_bench.recording.parameters:BenchParameters',
                                     'hexa_common.ros.node_main:SpinParameters']),
}


def test_parameter_tables_match_the_code():
    for key, (document, specs) in TABLES.items():
        text = (DOCS / document).read_text()
        match = re.search(rf'<!-- parameter-table:{key} -->\n(.*?)\n<!-- /parameter-table -->', text, re.S)
        assert match, f'{document} has no parameter table for {key}'
        assert match.group(1) == markdown_table([load(spec) for spec in specs]), (
            f'{document} is stale: regenerate with python -m hexa_common.core.parameter_table {" ".join(specs)}')


@pytest.mark.parametrize('spec', sorted({spec for _, specs in TABLES.values() for spec in specs}))
def test_every_range_a_node_describes_is_enforced_by_its_dataclass(spec):
    """Each node's descriptors and its dataclass take their ranges from one place: each bound holds in both
    (BenchParameters once took bag_split_seconds = -1)."""
    cls = load(spec)
    for f in parameter_fields(cls):
        low, high = f.metadata['minimum'], f.metadata['maximum']
        for outside in ([low - 1.0 - abs(low)] if low is not None else []) + ([2.0 * high + 1.0] if high else []):
            with pytest.raises(ValueError, match=f.name):
                cls(**{f.name: outside})
        if f.metadata['positive']:
            with pytest.raises(ValueError, match=f.name):
                cls(**{f.name: low})
        if f.metadata['choices']:
            with pytest.raises(ValueError, match=f.name):
                cls(**{f.name: 'none of them'})


def test_every_test_docs_equations_names_exists():
    """docs/equations.md cites, for each equation, the tests that check it: they must exist."""
    text = (DOCS / 'equations.md').read_text()
    cited = set(re.findall(r'`(test_\w+)`', text)) | set(re.findall(r'::(test_\w+)`', text))
    tests = DOCS.parent.glob('src/*/test/test_*.py')
    defined = {name for path in (*tests, *DOCS.parent.glob('test/test_*.py'))
               for name in re.findall(r'^def (test_\w+)', path.read_text(), re.M)}
    assert len(cited) > 25 and cited <= defined, sorted(cited - defined)


TOPIC_DOCS = ('dynamics_node.md', 'controller_node.md')


def _qos_words(qos):
    """(reliability, depth, durability) of a QoS, as the docs write them."""
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

    qos = qos if isinstance(qos, QoSProfile) else QoSProfile(depth=qos)
    reliable = 'RELIABLE' if qos.reliability == ReliabilityPolicy.RELIABLE else 'BEST_EFFORT'
    latched = 'TRANSIENT_LOCAL' if qos.durability == DurabilityPolicy.TRANSIENT_LOCAL else 'VOLATILE'
    return reliable, qos.depth, latched


@pytest.mark.parametrize('doc', TOPIC_DOCS)
def test_the_topic_tables_give_the_interfaces_types_and_qos(doc):
    """Each row of a node's topic table names a topic of hexa_common.ros.interface, with its type and the
    QoS the node uses on that side ('in': the subscription's, 'out': the publisher's; 'same': the row above's)."""
    from hexa_common.ros.interface import TOPICS

    by_name = {topic.name: topic for topic in TOPICS}
    rows = [[cell.strip() for cell in line.strip().strip('|').split('|')]
            for line in (DOCS / doc).read_text().splitlines() if re.match(r'\| `[^`]+` \| \w+_msgs/\w+ \|', line)]
    assert len(rows) >= 4
    previous = None
    for name, type_name, direction, qos_cell, *_ in rows:
        topic = by_name[name.strip('`')]
        assert type_name == topic.type_name.replace('/msg/', '/'), (doc, name)
        qos = topic.reader_qos if direction == 'in' else topic.qos
        if qos_cell.startswith('same'):
            assert _qos_words(qos) == previous, (doc, name)
        elif (found := re.match(r'(RELIABLE|BEST_EFFORT), (?:KEEP_LAST|depth) (\d+)', qos_cell)):
            durability = 'TRANSIENT_LOCAL' if 'TRANSIENT_LOCAL' in qos_cell else 'VOLATILE'
            assert (found[1], int(found[2]), durability) == _qos_words(qos), (doc, name, qos_cell)
        else:
            continue  # a row that gives no QoS
        previous = _qos_words(qos)
