"""A Fast DDS profile for one of two hosts that run one suite between them: UDP over their link only.

    python -m hexa_common.ros.two_hosts <this host's address> <the other host's address> > profile.xml

The participants of a process given this profile (FASTRTPS_DEFAULT_PROFILES_FILE, with
ROS_AUTOMATIC_DISCOVERY_RANGE=SYSTEM_DEFAULT so that rmw_fastrtps adds nothing of its own)
send and receive UDP on two interfaces only: this host's address on the link and 127.0.0.1,
for the nodes beside it. No shared memory: a segment in /dev/shm is shared by every network
namespace of a machine, so two "hosts" made of namespaces could otherwise meet through it.
Discovery starts from the other host's address and the loopback, with the workspace's
announcement timing (config/fastdds_discovery.xml: new nodes are matched in tenths of a
second). Whatever the link is (a veth pair, a LAN), DDS reaches no interface but these two.
"""

from __future__ import annotations

import ipaddress
import sys
from collections.abc import Sequence

_PROFILE = '''<?xml version="1.0" encoding="UTF-8" ?>
<!-- written by `python -m hexa_common.ros.two_hosts {own} {peer}`: UDP on {own} and 127.0.0.1 only -->
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <transport_descriptors>
    <transport_descriptor>
      <transport_id>two_hosts_udp</transport_id>
      <type>UDPv4</type>
      <interfaceWhiteList><address>{own}</address><address>127.0.0.1</address></interfaceWhiteList>
      <maxInitialPeersRange>32</maxInitialPeersRange>
    </transport_descriptor>
  </transport_descriptors>
  <participant profile_name="hexa_two_hosts" is_default_profile="true">
    <rtps>
      <useBuiltinTransports>false</useBuiltinTransports>
      <userTransports><transport_id>two_hosts_udp</transport_id></userTransports>
      <builtin>
        <discovery_config>
          <leaseAnnouncement><nanosec>500000000</nanosec></leaseAnnouncement>
          <initialAnnouncements>
            <count>10</count>
            <period><nanosec>50000000</nanosec></period>
          </initialAnnouncements>
        </discovery_config>
        <initialPeersList>
          <locator><udpv4><address>{peer}</address></udpv4></locator>
          <locator><udpv4><address>127.0.0.1</address></udpv4></locator>
        </initialPeersList>
      </builtin>
    </rtps>
  </participant>
</profiles>
'''
DISCOVERY_RANGE = 'SYSTEM_DEFAULT'  # the profile decides the interfaces, not rmw_fastrtps's range


def two_hosts_profile(own: str, peer: str) -> str:
    """The profile's XML for the host at `own` whose other host is at `peer` (IPv4 addresses)."""
    addresses = []
    for name, text in (('this host', own), ('the other host', peer)):
        try:
            addresses.append(str(ipaddress.IPv4Address(text)))
        except ValueError:
            raise ValueError(f"{name}'s address must be an IPv4 address, got {text!r}") from None
    if addresses[0] == addresses[1]:
        raise ValueError(f'the two hosts must have different addresses, both are {addresses[0]}')
    return _PROFILE.format(own=addresses[0], peer=addresses[1])


def main(argv: Sequence[str] | None = None) -> int:
    arguments = list(sys.argv[1:] if argv is None else argv)
    if len(arguments) != 2:
        print('usage: python -m hexa_common.ros.two_hosts <this host address> <other host address>', file=sys.stderr)
        return 2
    try:
        sys.stdout.write(two_hosts_profile(*arguments))
    except ValueError as error:
        print(f'two_hosts: {error}', file=sys.stderr)
        return 2
    return 0


if __name__ == '__main__':
    sys.exit(main())
