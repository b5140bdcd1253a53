"""The rotor-failure detector and the fault mix on their own: readings in, verdicts and wrenches out.

The flights through a stop, in the model, are in hexa_bench (test_rotor_failure_flight).
"""


import numpy as np
import pytest

from hexa_common.core.vehicle import VehicleParameters, allocation_matrix
from hexa_control.control.allocation import ControlAllocator
from hexa_control.control.fault_detection import FailureDetection, ReadingRefusal, RotorFailureDetector

FIREFLY = VehicleParameters()
PERIOD_NS = 4_000_000


def test_every_motor_spun_down_at_once_is_not_six_failures():
    """The simulator's failsafe (commands late on a loaded machine) stops every motor together: a controller
    that took that for six stopped rotors had nothing left to mix with, and its node crashed."""
    detector = RotorFailureDetector(FailureDetection(), 6)
    for k in range(200):  # 0.8 s of every rotor at 0 while commanded 500 rad/s
        assert detector.update([500.0] * 6, [0.0] * 6, k * PERIOD_NS).found == ()
    assert detector.detected == {}
    # Two stopped at once, four still turning: both are found.
    found = [f.rotor for k in range(200, 240) for f in detector.update([500.0] * 6, [0.0, 0.0] + [500.0] * 4,
                                                                        k * PERIOD_NS).found]
    assert found == [0, 1]


def test_a_vehicle_with_every_rotor_stopped_gets_zero_commands_not_an_error():
    allocator = ControlAllocator(FIREFLY, failed=range(6))
    allocation = allocator.allocate(FIREFLY.weight, 0.1, -0.1, 0.01)
    assert allocation.rotor_speeds == (0.0,) * 6 and not allocator.holds_yaw
    assert allocation.roll_pitch_scale == allocation.yaw_scale == 0.0


def test_the_fault_mix_keeps_thrust_roll_and_pitch_without_the_stopped_rotor():
    allocation = allocation_matrix(FIREFLY) / FIREFLY.thrust_coefficient
    for rotor in range(6):
        mix = ControlAllocator(FIREFLY, failed=[rotor]).allocate(FIREFLY.weight, 0.05, -0.03, 0.0)
        wrench = allocation @ np.array(mix.rotor_thrusts)
        assert mix.rotor_thrusts[rotor] == 0.0 and min(mix.rotor_thrusts) >= 0.0
        assert wrench[:3] == pytest.approx([FIREFLY.weight, 0.05, -0.03], abs=1e-6)  # yaw weighs 1e-3 of them


LOW_ROTOR_1, TURNING = [0.0] + [500.0] * 5, [500.0] * 6


def test_readings_that_do_not_cover_the_window_never_declare_a_stop():
    """The forgeries of issue #25, against the detector: none gives up a healthy rotor."""
    detector = RotorFailureDetector(FailureDetection(), 6)
    for k in range(3):  # three messages 0.06 s apart claiming rotor 1 at 0, and nothing between them
        judgement = detector.update(TURNING, LOW_ROTOR_1, k * 60_000_000, clock_ns=k * 60_000_000)
        assert judgement.refused is None and judgement.found == ()
    for k in range(100):  # a forgery at every state, before the world's own reading of it
        stamp = 200_000_000 + k * PERIOD_NS
        assert detector.update(TURNING, LOW_ROTOR_1, stamp, stamp).found == ()
        assert detector.update(TURNING, TURNING, stamp, stamp).refused is None  # the same stamp: judged too
    for k in range(100):  # stamped one period ahead of the world: the world's readings come late
        stamp = 700_000_000 + k * PERIOD_NS
        assert detector.update(TURNING, LOW_ROTOR_1, stamp + PERIOD_NS, stamp).found == ()
        assert detector.update(TURNING, TURNING, stamp, stamp).refused is ReadingRefusal.STALE
    assert detector.detected == {}


def test_stale_and_future_readings_are_refused_and_a_real_stop_is_still_found():
    detector = RotorFailureDetector(FailureDetection(), 6)
    assert detector.update(TURNING, TURNING, 40 * PERIOD_NS, 40 * PERIOD_NS).refused is None
    assert detector.update(TURNING, LOW_ROTOR_1, 0, 40 * PERIOD_NS).refused is ReadingRefusal.STALE
    ahead = 40 * PERIOD_NS + 10_000_001  # past the 10 ms tolerance
    assert detector.update(TURNING, LOW_ROTOR_1, ahead, 40 * PERIOD_NS).refused is ReadingRefusal.FUTURE
    found = [f.rotor for k in range(41, 80) for f in detector.update(TURNING, LOW_ROTOR_1, k * PERIOD_NS,
                                                                     k * PERIOD_NS).found]
    assert found == [0] and detector.detected[0].detected_ns - detector.detected[0].suspect_since_ns == 100_000_000


def test_a_gap_in_the_readings_restarts_the_window():
    detector = RotorFailureDetector(FailureDetection(), 6)
    stamps = [k * PERIOD_NS for k in range(20)] + [k * PERIOD_NS for k in range(26, 60)]  # 24 ms missing
    found = [(stamp, f.rotor) for stamp in stamps for f in detector.update(TURNING, LOW_ROTOR_1, stamp, stamp).found]
    assert found == [(26 * PERIOD_NS + 100_000_000, 0)]  # 0.1 s counted from after the gap


