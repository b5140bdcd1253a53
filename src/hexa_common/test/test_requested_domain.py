"""The domain a command line or ROS_DOMAIN_ID asks for, or a one-line error naming where it came from."""

import pytest

from hexa_common.ros.domains import requested_domain


def test_the_option_goes_first_then_the_environment_then_none(monkeypatch):
    monkeypatch.setenv('ROS_DOMAIN_ID', '42')
    assert requested_domain(7) == 7
    assert requested_domain(None) == 42
    monkeypatch.setenv('ROS_DOMAIN_ID', '  ')
    assert requested_domain(None) is None
    monkeypatch.delenv('ROS_DOMAIN_ID')
    assert requested_domain(None) is None


@pytest.mark.parametrize(('option', 'environment', 'words'), [
    (None, 'abc', "ROS_DOMAIN_ID must be a ROS domain id in 0-101 or 215-232, got 'abc'"),
    (None, '-1', "ROS_DOMAIN_ID must be a ROS domain id in 0-101 or 215-232, got '-1'"),
    (None, '150', "ROS_DOMAIN_ID must be a ROS domain id in 0-101 or 215-232, got '150'"),
    (233, '1', "--domain-id must be a ROS domain id in 0-101 or 215-232, got '233'"),
    (-3, '1', "--domain-id must be a ROS domain id in 0-101 or 215-232, got '-3'"),
])
def test_what_dds_cannot_take_is_refused_naming_its_source(option, environment, words, monkeypatch):
    monkeypatch.setenv('ROS_DOMAIN_ID', environment)
    with pytest.raises(ValueError) as refused:
        requested_domain(option)
    assert str(refused.value) == words
