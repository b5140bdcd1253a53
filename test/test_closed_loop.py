"""The controller node flying the real dynamics node, in lockstep, over real topics.

Each test starts `dynamics_node` (lockstep) and `controller_node` as processes on a private
domain. The probe follows sim time through `odom` and publishes setpoints as a scenario
script says; every figure the assertions use is printed.
"""

import math

import numpy as np
import pytest
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PoseStamped, Transform
from nav_msgs.msg import Odometry
from rclpy.serialization import serialize_message
from scipy.spatial.transform import Rotation
from sensor_msgs.msg import JointState
from trajectory_msgs.msg import MultiDOFJointTrajectory, MultiDOFJointTrajectoryPoint

from hexa_bench.testing.lockstep import LockstepRecorder
from hexa_common.core.vehicle import VehicleParameters
from hexa_common.ros.conversions import ns_from_time, time_from_ns
from hexa_common.ros.diagnostics import diagnostic_values

STARTUP = 30.0
PERIOD_NS = 4_000_000
VEHICLE = VehicleParameters()


def _pose(position, rotation=None, stamp_ns=0, frame='odom'):
    msg = PoseStamped()
    msg.header.frame_id = frame
    msg.header.stamp = time_from_ns(stamp_ns)
    msg.pose.position.x, msg.pose.position.y, msg.pose.position.z = map(float, position)
    x, y, z, w = (rotation or Rotation.identity()).as_quat()
    msg.pose.orientation.x, msg.pose.orientation.y, msg.pose.orientation.z, msg.pose.orientation.w = x, y, z, w
    return msg


class Flight:
    """One lockstep vehicle with its controller, flown by a scenario script.

    The whole setpoint script is queued in the controller (setpoints take effect at their
    stamps) before the dynamics node starts the clock, and the probe is one of the node's
    lockstep recorders, so time waits for it: the flight is the same and recorded whole,
    however slowly this test process keeps up.
    """

    def __init__(self, probe, start_node, dynamics=None, controller=None, setpoint_topic='setpoint'):
        self.probe, self.start_node, self.dynamics = probe, start_node, dynamics or {}
        self.setpoint_topic = setpoint_topic
        self.nodes = [start_node('hexa_control', 'controller_node',
                                 parameters={'use_sim_time': True, **(controller or {})})]
        self.diagnostics = probe.subscribe('/diagnostics', DiagnosticArray)
        self.setpoint_pub = probe.publisher(setpoint_topic, PoseStamped, qos=10_000)
        self.states = self.commands = None

    def fly(self, seconds, script=None):
        """Queue script(t, stamp_ns) for every period up to `seconds`, then run the flight."""
        setpoints, previous = [], None
        for k in range(round(seconds * 1e9 / PERIOD_NS) + 1):
            setpoint = script(k * PERIOD_NS * 1e-9, k * PERIOD_NS) if script else None
            if setpoint is not None and (previous is None or setpoint.pose != previous.pose):
                setpoints.append(setpoint)
                previous = setpoint
        self.probe.wait_for_subscribers(self.setpoint_topic)
        for setpoint in setpoints:
            self.setpoint_pub.publish(setpoint)
        self.probe.spin_until(lambda: self._queued() >= len(setpoints), STARTUP, 'the controller to queue the script',
                              watch=self.nodes)
        recorder = LockstepRecorder(self.probe)
        self.states, self.commands = recorder.states, recorder.commands
        self.nodes.append(self.start_node('hexa_dynamics', 'dynamics_node', parameters={
            'lockstep': True, 'lockstep_recorders': [self.probe.node.get_fully_qualified_name()], **self.dynamics}))
        end = round(seconds * 1e9)
        # The state at `seconds` and the answer to the one before it: the world steps past a state
        # once its recorder holds the answer to the previous one, so that last answer can come later.
        self.probe.spin_until(lambda: self.states and ns_from_time(self.states[-1].header.stamp) >= end
                              and self.commands and ns_from_time(self.commands[-1].header.stamp) >= end - PERIOD_NS,
                              STARTUP + 10 * seconds, f'{seconds} s of sim time, answered', watch=self.nodes)

    def _queued(self):
        for msg in reversed(self.diagnostics):
            values = diagnostic_values(msg, 'hexa_controller')
            if values:
                return int(values['queued_setpoints'])
        return -1

def _series(flight):
    """Distinct states: times (s), positions (ENU), rotations."""
    by_stamp = {}
    for msg in flight.states:
        by_stamp.setdefault(ns_from_time(msg.header.stamp), msg)
    stamps = sorted(by_stamp)
    assert stamps[0] == 0, f'the record starts at {stamps[0]} ns, not at t = 0'
    t = np.array(stamps) * 1e-9
    p = np.array([[m.pose.pose.position.x, m.pose.pose.position.y, m.pose.pose.position.z]
                  for m in (by_stamp[s] for s in stamps)])
    r = Rotation.from_quat([[o.x, o.y, o.z, o.w] for o in (by_stamp[s].pose.pose.orientation for s in stamps)])
    return t, p, r


def _controller_diagnostics(flight):
    for msg in reversed(flight.diagnostics):
        values = diagnostic_values(msg, 'hexa_controller')
        if values:
            return values
    return {}


def _step_response(t, values, start, target, t_step):
    """10-90 % rise time, overshoot fraction and 2 % settling time after t_step."""
    keep = t >= t_step
    t, fraction = t[keep] - t_step, (np.asarray(values)[keep] - start) / (target - start)
    rise = t[np.argmax(fraction >= 0.9)] - t[np.argmax(fraction >= 0.1)]
    outside = np.nonzero(np.abs(fraction - 1.0) > 0.02)[0]
    settle = t[outside[-1] + 1] if len(outside) else 0.0
    return rise, max(0.0, fraction.max() - 1.0), settle


def test_take_off_to_one_metre_and_hold(probe, start_node):
    flight = Flight(probe, start_node)
    flight.fly(9.0, lambda t, stamp: _pose((0.0, 0.0, 1.0), stamp_ns=stamp) if t < 0.1 else None)
    t, p, _ = _series(flight)
    errors = np.linalg.norm(p[t >= 5.0] - [0.0, 0.0, 1.0], axis=1)
    rms = math.sqrt(np.mean(errors**2))
    lift_off = t[np.argmax(p[:, 2] > 0.01)]
    print(f'take-off: lifted at {lift_off:.2f} s, RMS position error from 5 to 9 s = {rms * 1000:.2f} mm')
    assert rms < 0.01 and p[:, 2].min() >= 0.0


def _hover_at(probe, start_node, altitude=5.0, yaw=0.0, mode='position'):
    return Flight(probe, start_node, dynamics={'initial_position': [0.0, 0.0, altitude], 'initial_yaw': yaw},
                  controller={'mode': mode})


def test_roll_step_in_attitude_mode(probe, start_node):
    flight = _hover_at(probe, start_node, mode='attitude')
    target = Rotation.from_euler('x', 20.0, degrees=True)
    flight.fly(3.0, lambda t, stamp: _pose((0.0, 0.0, 5.0), target, stamp) if t >= 0.5 else None)
    t, _, r = _series(flight)
    roll = np.degrees(r.as_euler('ZYX')[:, 2])
    rise, overshoot, settle = _step_response(t, roll, 0.0, 20.0, 0.5)
    print(f'20° roll step: rise (10-90 %) {rise:.3f} s, overshoot {overshoot:.1%}, settles (2 %) in {settle:.3f} s')
    assert rise < 0.3 and overshoot < 0.10 and settle < 1.0


def test_yaw_step_of_ninety_degrees(probe, start_node):
    flight = _hover_at(probe, start_node)
    target = Rotation.from_euler('z', 90.0, degrees=True)
    flight.fly(4.0, lambda t, stamp: _pose((0.0, 0.0, 5.0), target, stamp) if t >= 0.5 else None)
    t, p, r = _series(flight)
    yaw = np.degrees(np.unwrap(r.as_euler('ZYX')[:, 0]))
    _, overshoot, settle = _step_response(t, yaw, 0.0, 90.0, 0.5)
    drift = np.abs(p - [0.0, 0.0, 5.0]).max()
    print(f'90° yaw step: settles (2 %) in {settle:.3f} s, overshoot {overshoot:.1%}, largest position drift '
          f'{drift * 1000:.1f} mm')
    assert settle < 2.0


def test_yaw_step_across_the_seam_turns_the_short_way(probe, start_node):
    flight = _hover_at(probe, start_node, yaw=math.radians(170.0))
    target = Rotation.from_euler('z', -170.0, degrees=True)
    flight.fly(3.0, lambda t, stamp: _pose((0.0, 0.0, 5.0), target, stamp) if t >= 0.5 else None)
    t, _, r = _series(flight)
    yaw = np.degrees(r.as_euler('ZYX')[:, 0])
    print(f'170° -> -170°: heading stays within [{np.abs(yaw).min():.1f}°, 180°] of either side, ends at '
          f'{yaw[-1]:.2f}°')
    assert np.abs(yaw).min() > 165.0  # it went through 180°, never back through 0°
    assert yaw[-1] == pytest.approx(-170.0, abs=1.0)


def test_position_step_of_one_metre(probe, start_node):
    flight = _hover_at(probe, start_node)
    flight.fly(5.0, lambda t, stamp: _pose((1.0, 0.0, 5.0), stamp_ns=stamp) if t >= 0.5 else None)
    t, p, _ = _series(flight)
    rise, overshoot, settle = _step_response(t, p[:, 0], 0.0, 1.0, 0.5)
    print(f'1 m step: rise {rise:.3f} s, overshoot {overshoot:.1%}, settles (2 %) in {settle:.3f} s')
    assert settle < 3.0 and overshoot < 0.10


def test_a_pose_on_command_pose_is_flown_as_a_setpoint_is(probe, start_node, busy_cores):
    """RotorS's topic for a pose setpoint: the same PoseStamped, the same queue, the same step response,
    under two busy loops (lockstep: the flight is the same)."""
    flight = Flight(probe, start_node, dynamics={'initial_position': [0.0, 0.0, 5.0]},
                    setpoint_topic='command/pose')
    flight.fly(4.0, lambda t, stamp: _pose((1.0, 0.0, 5.0), stamp_ns=stamp) if t >= 0.5 else None)
    t, p, _ = _series(flight)
    _rise, overshoot, settle = _step_response(t, p[:, 0], 0.0, 1.0, 0.5)
    print(f'1 m step on command/pose: overshoot {overshoot:.1%}, settles (2 %) in {settle:.3f} s')
    assert settle < 3.0 and overshoot < 0.10


def test_unreachable_setpoint_keeps_integrators_bounded_and_recovers(probe, start_node):
    flight = _hover_at(probe, start_node, altitude=10.0)

    def script(t, stamp):
        return _pose((60.0, -40.0, 90.0) if t < 4.0 else (0.0, 0.0, 10.0), stamp_ns=stamp)

    flight.fly(24.0, script)
    t, p, _ = _series(flight)
    values = _controller_diagnostics(flight)
    # Every /diagnostics of the controller during the flight (2 Hz of wall time) carries its I terms.
    integrators = [[float(v) for v in diagnostic_values(m, 'hexa_controller')['integrators'].split()]
                   for m in flight.diagnostics if 'integrators' in diagnostic_values(m, 'hexa_controller')]
    assert len(integrators) >= 2
    bound = np.abs(integrators).max(axis=0)
    end_error = np.linalg.norm(p[-1] - [0.0, 0.0, 10.0])
    print(f'saturation: {values["saturated_commands"]} saturated commands, largest |I| terms {np.round(bound, 3)}, '
          f'final position error {end_error * 1000:.1f} mm')
    assert int(values['saturated_commands']) > 0
    assert bound[0] <= 1.5 and bound[1] <= 1.5 and bound[2] <= 1.0  # the limits the gains give: 0.5 max speed, ...
    assert end_error < 0.05


def test_flip_through_ninety_degrees_pitch(probe, start_node):
    flight = _hover_at(probe, start_node, altitude=10.0, mode='attitude')
    start, duration = 0.5, 1.5

    def script(t, stamp):
        x = min(max((t - start) / duration, 0.0), 1.0)
        angle = 2 * math.pi * (10 * x**3 - 15 * x**4 + 6 * x**5)
        # Pitch about the body y axis; in FLU a nose-up pitch is negative about y.
        return _pose((0.0, 0.0, 10.0), Rotation.from_rotvec([0.0, -angle, 0.0]), stamp)

    flight.fly(6.0, script)
    t, p, r = _series(flight)
    pitch = np.degrees(r.as_euler('ZYX')[:, 1])
    # Answers to consecutive states, each once (the recorder also keeps the answers to republished states).
    by_stamp = {}
    for m in flight.commands:
        by_stamp.setdefault(ns_from_time(m.header.stamp), [VEHICLE.thrust_coefficient * w * w for w in m.velocity])
    pairs = [(by_stamp[s], by_stamp[s + PERIOD_NS]) for s in sorted(by_stamp) if s + PERIOD_NS in by_stamp]
    # Every answer but perhaps the last (the flight ends when the last state is heard).
    assert len(pairs) >= round(6.0e9 / PERIOD_NS) - 1, f'{len(pairs)} consecutive answers recorded'
    jump = max(np.abs(np.subtract(b, a)).max() for a, b in pairs)
    limit = VEHICLE.thrust_coefficient * VEHICLE.max_rotor_speed**2
    tilt_after = np.degrees(r[-1].magnitude())
    print(f'flip: pitch spans {pitch.min():.1f}° to {pitch.max():.1f}°, largest rotor-thrust change between commands '
          f'{jump:.2f} N ({jump / limit:.0%} of a rotor\'s range; {len(pairs)} consecutive pairs), final tilt '
          f'{tilt_after:.2f}°, final altitude {p[-1, 2]:.2f} m')
    assert pitch.max() > 85.0 or pitch.min() < -85.0
    assert jump < 0.15 * limit
    assert tilt_after < 1.0 and abs(p[-1, 2] - 10.0) < 0.5


@pytest.mark.parametrize('kind', ['nan_setpoint', 'unknown_frame_setpoint', 'nan_odometry', 'unknown_frame_odometry',
                                  'malformed_odometry', 'nan_trajectory'])
def test_bad_controller_input_is_rejected_and_counted(probe, start_node, kind):
    controller = start_node('hexa_control', 'controller_node')
    commands = probe.subscribe('command/motor_speed', JointState)
    diagnostics = probe.subscribe('/diagnostics', DiagnosticArray)
    odometry_pub = probe.publisher('odom', Odometry)
    setpoint_pub = probe.publisher('setpoint', PoseStamped)
    probe.wait_for_subscribers('odom')
    counter = {
        'nan_setpoint': 'rejected_setpoint_non_finite', 'unknown_frame_setpoint': 'rejected_setpoint_frame',
        'nan_odometry': 'rejected_odometry_non_finite', 'unknown_frame_odometry': 'rejected_odometry_frame',
        'malformed_odometry': 'rejected_odometry_malformed', 'nan_trajectory': 'rejected_trajectory_non_finite',
    }[kind]
    trajectory_pub = probe.publisher('command/trajectory', MultiDOFJointTrajectory)
    state = Odometry()
    state.header.frame_id = 'odom'
    state.pose.pose.position.z = 3.0
    for i in range(1, 40):
        state.header.stamp = time_from_ns(i * 4_000_000)
        bad = Odometry()
        bad.header.stamp = state.header.stamp
        if kind == 'nan_odometry':
            bad.header.frame_id, bad.pose.pose.position.x = 'odom', math.nan
            odometry_pub.publish(bad)
        elif kind == 'unknown_frame_odometry':
            bad.header.frame_id = 'map'
            odometry_pub.publish(bad)
        elif kind == 'malformed_odometry':  # bytes sent raw on the topic: an Odometry cut short
            odometry_pub.publish(serialize_message(state)[:30])
        elif kind == 'nan_setpoint':
            setpoint_pub.publish(_pose((math.nan, 0.0, 3.0)))
        elif kind == 'nan_trajectory':
            trajectory = MultiDOFJointTrajectory()
            trajectory.header.frame_id = 'odom'
            trajectory.points = [MultiDOFJointTrajectoryPoint(transforms=[Transform()])]
            trajectory.points[0].transforms[0].translation.x = math.nan
            trajectory_pub.publish(trajectory)
        else:
            setpoint_pub.publish(_pose((0.0, 0.0, 3.0), frame='map'))
        odometry_pub.publish(state)
        probe.spin_until(lambda n=i: len(commands) >= n, 10.0, 'a command', watch=[controller])

    def counted():
        return any(int(diagnostic_values(m, 'hexa_controller').get(counter, 0)) > 0 for m in diagnostics)

    probe.spin_until(counted, 10.0, f'{counter} in /diagnostics', watch=[controller])
    assert controller.poll() is None
    assert all(math.isfinite(w) for m in commands for w in m.velocity)
    hover = VEHICLE.hover_rotor_speed
    assert abs(np.mean(commands[-1].velocity) - hover) < 0.2 * hover  # still holding 3 m on good input


def test_rate_source_imu_waits_for_the_gyroscope_of_its_stamp_and_refuses_a_forged_one(probe, start_node):
    """With rate_source imu an odometry is answered only once the imu of its stamp is in; a non-finite or absurd
    gyroscope reading is refused and counted, and the odometry it would have paired still waits for a good one."""
    from sensor_msgs.msg import Imu

    controller = start_node('hexa_control', 'controller_node', parameters={'rate_source': 'imu'})
    commands = probe.subscribe('command/motor_speed', JointState)
    diagnostics = probe.subscribe('/diagnostics', DiagnosticArray)
    odometry_pub, imu_pub = probe.publisher('odom', Odometry), probe.publisher('imu', Imu)
    probe.wait_for_subscribers('odom')
    probe.wait_for_subscribers('imu')
    state = Odometry()
    state.header.frame_id, state.header.stamp = 'odom', time_from_ns(4_000_000)
    state.pose.pose.position.z, state.pose.pose.orientation.w = 3.0, 1.0
    odometry_pub.publish(state)
    for bad in (math.nan, 1e6):  # forged: not finite, then far beyond input_max_body_rate
        reading = Imu()
        reading.header.stamp, reading.angular_velocity.x = state.header.stamp, bad
        imu_pub.publish(reading)

    def counted(name):
        return any(int(diagnostic_values(m, 'hexa_controller').get(name, 0)) > 0 for m in diagnostics)

    probe.spin_until(lambda: counted('rejected_imu_non_finite') and counted('rejected_imu_out_of_bounds'), 10.0,
                     'both refusals in /diagnostics', watch=[controller])
    assert not commands  # nothing answered on a refused gyroscope
    good = Imu()
    good.header.stamp = state.header.stamp
    imu_pub.publish(good)
    probe.spin_until(lambda: len(commands) == 1, 10.0, 'the command once the good imu is in', watch=[controller])
    assert ns_from_time(commands[0].header.stamp) == 4_000_000 and controller.poll() is None


@pytest.mark.parametrize('parameter, value', [('attitude_kp', -1.0), ('max_tilt', 1.5), ('mode', 'acro'),
                                              ('mass', 0.0), ('busy_wait', -0.002)])
def test_invalid_controller_parameter_at_start_up_exits_naming_it(start_node, parameter, value):
    controller = start_node('hexa_control', 'controller_node', parameters={parameter: value})
    assert controller.wait(timeout=STARTUP) != 0
    assert parameter in controller.output


def test_invalid_controller_parameter_at_run_time_is_refused(probe, start_node):
    start_node('hexa_control', 'controller_node')
    refused = probe.set_parameter('/hexa_controller', 'rate_kp', -3.0)
    assert not refused.successful and 'rate_kp' in refused.reason
    assert probe.get_parameter('/hexa_controller', 'rate_kp') == 25.0
    refused = probe.set_parameter('/hexa_controller', 'mode', 'acro')
    assert not refused.successful and 'mode' in refused.reason
    assert probe.set_parameter('/hexa_controller', 'mode', 'attitude').successful
    assert probe.get_parameter('/hexa_controller', 'mode') == 'attitude'


def test_without_a_setpoint_it_idles_on_the_ground(probe, start_node):
    flight = Flight(probe, start_node)
    flight.fly(2.0)
    t, p, _ = _series(flight)
    assert np.abs(p).max() == 0.0
    assert all(max(m.velocity) == 0.0 for m in flight.commands)
    print(f'on the ground, no setpoint: {len(flight.commands)} commands, all zero; the vehicle never moved')


def test_without_a_setpoint_it_holds_where_it_starts(probe, start_node):
    flight = _hover_at(probe, start_node, altitude=3.0, yaw=0.7)
    flight.fly(5.0)
    t, p, r = _series(flight)
    drift = np.abs(p - [0.0, 0.0, 3.0]).max()
    heading = np.degrees(r[-1].as_euler('ZYX')[0])
    print(f'in the air, no setpoint: largest drift {drift * 1000:.2f} mm over 5 s, heading {heading:.2f}°')
    assert drift < 0.01 and heading == pytest.approx(math.degrees(0.7), abs=0.5)
