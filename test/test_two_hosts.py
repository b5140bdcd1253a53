"""#31 point 3: one world across two hosts. The world runs in another network namespace, joined to
this one by a veth pair, and the controllers, the bench and hexa_suite here; DDS reaches the other
side over that link only (a UDP-only profile per host: no shared memory, no loopback between them).
Lockstep makes the split run deterministic: its bag holds the bytes of the same flight on one host."""

import subprocess
import time
from collections import defaultdict

import pytest
from rosbags.highlevel import AnyReader

from hexa_bench.bringup.processes import executable_path
from hexa_bench.recording.recorder import TYPESTORE, recording_parts
from hexa_common.ros.domains import ros_environment
from hexa_common.ros.two_hosts import DISCOVERY_RANGE, two_hosts_profile

SUITE = executable_path('hexa_bench', 'hexa_suite')


def _suite(domain_id, output, environment=None, *extra):
    return subprocess.run([SUITE, 'waypoints', '--vehicles', '2', '--domain-id', str(domain_id), '--quiet',
                           '--no-figures', '--output', str(output), *extra],
                          env=ros_environment(domain_id) | (environment or {}), capture_output=True, text=True,
                          timeout=600, check=False)


def _recorded(output):
    """Per topic, every message of the run's bag as (log time, bytes)."""
    found = defaultdict(list)
    with AnyReader(recording_parts(output / 'recording' / 'bag'), default_typestore=TYPESTORE) as reader:
        for connection, log_time, data in reader.messages():
            found[connection.topic].append((log_time, bytes(data)))
    return found


@pytest.mark.xdist_group('waypoints_of_two')
def test_a_world_on_another_host_records_the_bytes_of_the_same_flight_on_one(other_host, test_domain, tmp_path,
                                                                             busy_cores, waypoints_of_two):
    """The one-host side is the shared run conftest's waypoints_of_two flies, under the same busy loops."""
    host = other_host
    profiles = {}
    for name, own, peer in (('here', host.here, host.there), ('there', host.there, host.here)):
        profiles[name] = tmp_path / f'{name}.xml'
        profiles[name].write_text(two_hosts_profile(own, peer))
    one_host_output, _stdout, one_host_wall = waypoints_of_two
    before = host.link_bytes()
    with test_domain() as domain_id:
        started = time.monotonic()
        split = _suite(domain_id, tmp_path / 'two_hosts',
                       {'FASTRTPS_DEFAULT_PROFILES_FILE': str(profiles['here']),
                        'ROS_AUTOMATIC_DISCOVERY_RANGE': DISCOVERY_RANGE},
                       '--world-prefix',
                       f'ip netns exec {host.namespace} env FASTRTPS_DEFAULT_PROFILES_FILE={profiles["there"]}')
        two_hosts_wall = time.monotonic() - started
    print(split.stdout[-1500:])
    assert split.returncode == 0, split.stderr
    crossed = host.link_bytes() - before
    print(f'one host {one_host_wall:.1f} s, two hosts {two_hosts_wall:.1f} s (busy loops on both cores), '
          f'{crossed / 1e6:.1f} MB over the link')
    one_host, two_hosts = _recorded(one_host_output), _recorded(tmp_path / 'two_hosts')
    assert sorted(one_host) == sorted(two_hosts)
    states = sum(len(one_host[f'/hexa{k}/odom']) for k in (1, 2))
    assert states == 2 * (round(22.0 / 0.004) + 1), states  # every state of both vehicles, 22 s at 250 Hz
    for topic in one_host:
        assert [data for _, data in two_hosts[topic]] == [data for _, data in one_host[topic]], \
            f'{topic} differs between one host and two'
    # The world was on the other side: every state it published crossed the link (an odometry is ~700 bytes).
    assert crossed > states * 700, crossed
