"""The two-host DDS profile: UDP on the two given addresses only, no shared memory, bad addresses refused."""

from xml.etree import ElementTree

import pytest

from hexa_common.ros.two_hosts import main, two_hosts_profile

NS = {'p': 'http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles'}


def test_the_profile_speaks_udp_on_this_hosts_address_and_loopback_and_starts_from_the_other():
    root = ElementTree.fromstring(two_hosts_profile('10.1.2.1', '10.1.2.2'))
    transport = root.find('p:transport_descriptors/p:transport_descriptor', NS)
    assert transport.findtext('p:type', namespaces=NS) == 'UDPv4'
    assert [a.text for a in transport.findall('p:interfaceWhiteList/p:address', NS)] == ['10.1.2.1', '127.0.0.1']
    participant = root.find('p:participant', NS)
    assert participant.get('is_default_profile') == 'true'
    rtps = participant.find('p:rtps', NS)
    assert rtps.findtext('p:useBuiltinTransports', namespaces=NS) == 'false'  # so no shared memory
    assert [t.text for t in rtps.findall('p:userTransports/p:transport_id', NS)] == [transport.findtext(
        'p:transport_id', namespaces=NS)]
    peers = rtps.findall('p:builtin/p:initialPeersList/p:locator/p:udpv4/p:address', NS)
    assert [a.text for a in peers] == ['10.1.2.2', '127.0.0.1']


@pytest.mark.parametrize(('own', 'peer', 'says'), [
    ('10.1.2.1', '10.1.2.1', 'different addresses'),
    ('somehost', '10.1.2.2', "this host's address must be an IPv4 address"),
    ('10.1.2.1', '10.1.2.300', "the other host's address must be an IPv4 address"),
    ('10.1.2.1', '"><x/>', "the other host's address must be an IPv4 address"),
])
def test_bad_addresses_are_refused_with_their_reason(own, peer, says):
    with pytest.raises(ValueError, match=says):
        two_hosts_profile(own, peer)


def test_the_command_prints_the_profile_or_one_line_and_status_2(capsys):
    assert main(['10.1.2.1', '10.1.2.2']) == 0
    assert '<address>10.1.2.1</address>' in capsys.readouterr().out
    assert main(['10.1.2.1']) == 2
    assert capsys.readouterr().err.startswith('usage: ')
    assert main(['10.1.2.1', 'nope']) == 2
    assert capsys.readouterr().err == "two_hosts: the other host's address must be an IPv4 address, got 'nope'\n"
