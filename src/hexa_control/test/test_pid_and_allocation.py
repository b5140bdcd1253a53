"""The PID and the allocation on their own."""

import math
import os
import subprocess
import sys

import numpy as np
import pytest

from hexa_common.core.vehicle import VehicleParameters, allocation_matrix
from hexa_control.control.allocation import ControlAllocator
from hexa_control.control.pid import Pid, PidGains

VEHICLE = VehicleParameters()


def test_pid_output_is_limited_and_the_integrator_stops_while_saturated():
    pid = Pid(PidGains(kp=1.0, ki=10.0, output_limit=2.0))
    for _ in range(1000):
        output = pid.update(100.0, 0.0, 0.01)
    assert output == 2.0 and pid.saturated
    assert pid.integral == 0.0  # saturated from the first update: nothing was integrated
    # Unsaturated, it integrates as it should: ki * error * t.
    pid = Pid(PidGains(kp=0.0, ki=2.0))
    for _ in range(100):
        pid.update(1.0, 0.0, 0.01)
    assert pid.integral == pytest.approx(2.0)


@pytest.mark.parametrize('unsaturated', [0.5, -0.5, 3.0, -3.0, 0.0, -0.0, math.inf, -math.inf, math.nan])
def test_pid_clamps_as_the_builtins_max_and_min_do(unsaturated):
    """The clamps are written out (a controller runs nine PIDs a period); they must be max(-L, min(L, u)) to the
    bit, NaN (which the builtins clamp to +L) and the sign of zero included."""
    def same(a: float, b: float) -> bool:
        return (math.isnan(a) and math.isnan(b)) or (a == b and math.copysign(1.0, a) == math.copysign(1.0, b))

    limit = 2.0
    pid = Pid(PidGains(kp=1.0, output_limit=limit))
    output = pid.update(0.0, -unsaturated, 0.0)  # dt 0: kp * error + 0 - 0 * 0, then the clamp
    assert same(output, max(-limit, min(limit, 1.0 * (0.0 + unsaturated) + 0.0 - 0.0 * 0.0)))
    pid = Pid(PidGains(kp=0.0, ki=1.0, integral_limit=limit))
    pid.update(0.0, -unsaturated, 1.0)  # one second of ki * error, clamped into the integral
    if math.isnan(unsaturated):
        assert pid.integral == 0.0  # outside any integral zone: NaN is never integrated
    else:
        assert same(pid.integral, max(-limit, min(limit, 0.0 + 1.0 * (0.0 + unsaturated) * 1.0)))


def test_pid_integrator_stops_when_the_actuators_saturate_and_is_clamped():
    pid = Pid(PidGains(kp=0.0, ki=1.0, integral_limit=0.5))
    pid.update(1.0, 0.0, 0.1, actuators_saturated=True)
    assert pid.integral == 0.0
    for _ in range(100):
        pid.update(1.0, 0.0, 0.1)
    assert pid.integral == 0.5 and pid.integral_clamped


def test_pid_derivative_acts_on_the_measurement_through_a_low_pass():
    pid = Pid(PidGains(kp=0.0, kd=1.0, derivative_cutoff=5.0))
    pid.update(0.0, 0.0, 0.01)
    assert pid.update(10.0, 0.0, 0.01) == 0.0  # a setpoint step does not kick the output
    outputs = [pid.update(0.0, 0.01 * (i + 1), 0.01) for i in range(200)]  # measurement ramps at 1/s
    assert abs(outputs[0]) < 0.5  # filtered: the first sample sees a fraction of the rate
    assert outputs[-1] == pytest.approx(-1.0, rel=1e-6)


def test_pid_integrates_only_inside_its_zone():
    pid = Pid(PidGains(kp=0.0, ki=1.0, integral_zone=0.5))
    pid.update(1.0, 0.0, 1.0)
    assert pid.integral == 0.0
    pid.update(1.0, 0.6, 1.0)
    assert pid.integral == pytest.approx(0.4)


@pytest.mark.parametrize('field, value', [('kp', -1.0), ('ki', math.nan), ('kd', math.inf), ('output_limit', 0.0),
                                          ('derivative_cutoff', -5.0)])
def test_invalid_gains_raise_naming_the_field(field, value):
    with pytest.raises(ValueError, match=field):
        PidGains(**{'kp': 1.0, field: value})


def _wrench(allocation):
    speeds = np.array(allocation.rotor_speeds)
    return allocation_matrix(VEHICLE) @ speeds**2


def test_allocation_gives_the_wrench_asked_when_it_fits():
    allocator = ControlAllocator(VEHICLE)
    asked = (VEHICLE.weight, 0.2, -0.15, 0.05)
    result = allocator.allocate(*asked)
    assert not result.saturated
    np.testing.assert_allclose(_wrench(result), asked, atol=1e-12)


def test_allocation_under_saturation_keeps_roll_and_pitch_before_yaw():
    allocator = ControlAllocator(VEHICLE)
    asked = (VEHICLE.weight, 1.5, 1.0, 0.5)  # far more yaw than the headroom allows
    result = allocator.allocate(*asked)
    wrench = _wrench(result)
    assert result.roll_pitch_scale == 1.0 and result.yaw_scale < 1.0
    np.testing.assert_allclose(wrench[1:3], asked[1:3], atol=1e-9)
    # Little or no yaw is left (yaw_scale may be 0): the torque rebuilt from the speeds through a BLAS
    # product is then zero up to that product's round-off, which depends on the CPU's kernel.
    assert -1e-12 <= wrench[3] < asked[3]
    assert min(result.rotor_thrusts) >= 0.0 and max(result.rotor_thrusts) <= allocator.max_rotor_thrust + 1e-12


def test_allocation_never_asks_for_negative_thrust():
    allocator = ControlAllocator(VEHICLE)
    result = allocator.allocate(0.5, 3.0, 0.0, 0.0)  # little thrust, a big roll torque
    assert min(result.rotor_thrusts) >= 0.0
    assert result.thrust_shift > 0.0  # the collective rose to make room for the roll torque
    assert _wrench(result)[1] == pytest.approx(3.0 * result.roll_pitch_scale)


def test_allocation_clamps_speeds_to_the_motor_range():
    result = ControlAllocator(VEHICLE).allocate(1000.0, 0.0, 0.0, 0.0)
    assert max(result.rotor_speeds) == pytest.approx(VEHICLE.max_rotor_speed)
    assert ControlAllocator(VEHICLE).allocate(-5.0, 0.0, 0.0, 0.0).rotor_speeds == (0.0,) * 6


_MIX_BITS = """
from hexa_control.control.allocation import ControlAllocator
from hexa_common.core.vehicle import VehicleParameters
vehicle = VehicleParameters()
for allocator in (ControlAllocator(vehicle), ControlAllocator(vehicle, failed=[0])):
    for wrench in [(vehicle.weight, 0.2, -0.15, 0.05), (vehicle.weight, 1.5, 1.0, 0.5), (0.5, 3.0, 0.0, 0.0)]:
        print(' '.join(speed.hex() for speed in allocator.allocate(*wrench).rotor_speeds))
"""


def test_the_mix_is_the_same_bits_whatever_blas_kernel_numpy_picks():
    """The pseudo-inverse and the bounded least squares around a stopped rotor are plain Python floats
    (exact_linear_algebra), so the commands do not depend on which OpenBLAS kernel or numpy SIMD path
    this CPU gets: compared bit for bit."""
    runs = set()
    for core, disabled in [('', ''), ('Prescott', 'X86_V3 X86_V4 AVX512_ICL AVX512_SPR'), ('SandyBridge', '')]:
        env = {**os.environ, 'OPENBLAS_CORETYPE': core, 'NPY_DISABLE_CPU_FEATURES': disabled}
        runs.add(subprocess.run([sys.executable, '-c', _MIX_BITS], env=env, capture_output=True, text=True,
                                check=True, timeout=60).stdout)
    assert len(runs) == 1 and len(next(iter(runs)).split()) == 2 * 3 * VEHICLE.rotor_count
