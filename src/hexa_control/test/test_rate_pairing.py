"""rate_source imu: an odometry is flown with the gyroscope of its own stamp, whichever message comes first."""

from hexa_control.control.interfaces import FlightState
from hexa_control.control.rate_pairing import RatePairing

STATE = FlightState((0.0, 0.0, -2.0), (0.0, 0.0, 0.0), (1.0, 0.0, 0.0, 0.0), (9.0, 9.0, 9.0))


def _pairing():
    return RatePairing(lambda convention, rate: (rate[0], -rate[1], -rate[2]) if convention == 'enu' else rate)


def test_odometry_first_waits_for_its_imu_and_imu_first_waits_for_its_odometry():
    pairing = _pairing()
    assert pairing.odometry(STATE, 4_000_000, 'enu') is None
    assert pairing.imu(0, (5.0, 5.0, 5.0)) is None  # an older reading releases nothing
    state, stamp, convention = pairing.imu(4_000_000, (0.1, 0.2, 0.3))
    assert stamp == 4_000_000 and convention == 'enu' and state.angular_velocity == (0.1, -0.2, -0.3)
    assert state.position == STATE.position  # only the rate is the gyroscope's
    assert pairing.imu(8_000_000, (1.0, 2.0, 3.0)) is None
    state, stamp, _ = pairing.odometry(STATE, 8_000_000, 'ned')
    assert stamp == 8_000_000 and state.angular_velocity == (1.0, 2.0, 3.0)


def test_either_order_gives_the_same_state_and_a_republished_odometry_is_paired_again():
    first, second = _pairing(), _pairing()
    first.odometry(STATE, 12, 'enu')
    a = first.imu(12, (0.5, 0.0, 0.0))
    second.imu(12, (0.5, 0.0, 0.0))
    b = second.odometry(STATE, 12, 'enu')
    assert a == b
    assert second.odometry(STATE, 12, 'enu') == b  # lockstep sends the state again: the same answer


def test_only_the_newest_readings_are_kept():
    pairing = RatePairing(lambda convention, rate: rate, depth=4)
    for k in range(10):
        pairing.imu(k, (float(k), 0.0, 0.0))
    assert pairing.odometry(STATE, 3, None) is None and pairing.odometry(STATE, 9, None) is not None
