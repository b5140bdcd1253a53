"""The process that starts nodes switches only its own participant to loopback UDP."""

import json
import os
import subprocess
import sys
import textwrap

# In a child process: the switch changes os.environ for the rest of the process's life.
_SWITCH = textwrap.dedent('''
    import json, os
    from hexa_common.ros.domains import ros_environment
    from hexa_common.ros.loopback_participant import receive_over_loopback_udp
    receive_over_loopback_udp()
    receive_over_loopback_udp()  # a second call changes nothing more
    child = ros_environment(7)
    names = ('ROS_AUTOMATIC_DISCOVERY_RANGE', 'FASTRTPS_DEFAULT_PROFILES_FILE')
    print(json.dumps({'own': {n: os.environ.get(n) for n in names}, 'child': {n: child.get(n) for n in names}}))
''')


def _switched(**environment):
    env = {k: v for k, v in os.environ.items() if k not in ('ROS_AUTOMATIC_DISCOVERY_RANGE',
                                                           'FASTRTPS_DEFAULT_PROFILES_FILE')} | environment
    result = subprocess.run([sys.executable, '-c', _SWITCH], env=env, capture_output=True, text=True, timeout=60,
                            check=True)
    return json.loads(result.stdout)


def test_the_process_goes_loopback_and_its_children_get_the_environment_it_had():
    seen = _switched(ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST', FASTRTPS_DEFAULT_PROFILES_FILE='/ws/discovery.xml')
    assert seen['own']['ROS_AUTOMATIC_DISCOVERY_RANGE'] == 'SYSTEM_DEFAULT'
    assert seen['own']['FASTRTPS_DEFAULT_PROFILES_FILE'].endswith('share/hexa_common/config/fastdds_loopback_udp.xml')
    assert seen['child'] == {'ROS_AUTOMATIC_DISCOVERY_RANGE': 'LOCALHOST',
                             'FASTRTPS_DEFAULT_PROFILES_FILE': '/ws/discovery.xml'}


def test_children_of_a_process_with_no_profile_get_none_and_localhost():
    seen = _switched()
    assert seen['child'] == {'ROS_AUTOMATIC_DISCOVERY_RANGE': 'LOCALHOST', 'FASTRTPS_DEFAULT_PROFILES_FILE': None}
