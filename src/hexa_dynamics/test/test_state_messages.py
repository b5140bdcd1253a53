"""The world's state messages, packed as bytes, read back through rclpy as the state they were filled from."""

import random

import numpy as np
import pytest
from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Odometry
from rclpy.serialization import deserialize_message, serialize_message
from scipy.spatial.transform import Rotation
from sensor_msgs.msg import Imu, JointState

from hexa_common.core.frames import frame_convention
from hexa_common.core.vehicle import VehicleParameters
from hexa_common.ros.conversions import ns_from_time
from hexa_dynamics.physics.model import QuaternionModel
from hexa_dynamics.physics.state import VehicleState
from hexa_dynamics.ros.state_messages import StateMessages


def _random_state(rng, rotors):
    q = Rotation.random(random_state=rng.randrange(2**31)).as_quat(scalar_first=True)
    return VehicleState(tuple(rng.uniform(-9, 9) for _ in range(3)), tuple(rng.uniform(-5, 5) for _ in range(3)),
                        tuple(q), tuple(rng.uniform(-3, 3) for _ in range(3)),
                        tuple(rng.uniform(0, 838) for _ in range(rotors)))


@pytest.mark.parametrize(('convention', 'seed'), [('enu', 1), ('enu', 2), ('ned', 3), ('ned', 4)])
def test_every_state_message_reads_back_as_the_state(convention, seed):
    rng = random.Random(seed)
    params = VehicleParameters()
    model = QuaternionModel(params)
    frames = frame_convention(convention, 'hexa3/')
    messages = StateMessages(frames, params.rotor_names, 'hexa3/imu_link')
    for _ in range(3):  # refilled in place, as every period
        state, stamp_ns = _random_state(rng, params.rotor_count), rng.randrange(2**40)
        messages.fill(model, state, stamp_ns)
        odometry, pose, imu, motor = (deserialize_message(data, kind) for data, kind in
                                      zip(messages.data, (Odometry, PoseStamped, Imu, JointState), strict=True))
        for msg, data in zip((odometry, pose, imu, motor), messages.data, strict=True):
            assert ns_from_time(msg.header.stamp) == stamp_ns
            assert len(data) == len(serialize_message(msg))  # no field left out, none added
        assert (odometry.header.frame_id, odometry.child_frame_id) == (frames.world_frame, frames.body_frame)
        assert pose.header.frame_id == frames.world_frame and imu.header.frame_id == 'hexa3/imu_link'

        p, q = odometry.pose.pose.position, odometry.pose.pose.orientation
        np.testing.assert_array_equal((p.x, p.y, p.z), frames.position_from_core(state.position))
        expected = np.array(frames.quaternion_from_core(state.attitude))  # scalar-first
        expected *= np.sign(expected[0])  # published with w >= 0
        np.testing.assert_array_equal((q.w, q.x, q.y, q.z), expected)
        assert pose.pose == odometry.pose.pose and imu.orientation == q
        body_velocity = Rotation.from_quat(state.attitude, scalar_first=True).inv().apply(state.velocity)
        t = odometry.twist.twist
        np.testing.assert_allclose((t.linear.x, t.linear.y, t.linear.z), frames.body_vector_from_core(body_velocity),
                                   atol=1e-12)
        rate = frames.body_vector_from_core(state.angular_velocity)
        assert (t.angular.x, t.angular.y, t.angular.z) == rate
        assert (imu.angular_velocity.x, imu.angular_velocity.y, imu.angular_velocity.z) == rate
        force = imu.linear_acceleration
        assert (force.x, force.y, force.z) == frames.body_vector_from_core(model.specific_force(state))
        assert not any(odometry.pose.covariance) and not any(imu.linear_acceleration_covariance)
        assert list(motor.name) == list(params.rotor_names) and list(motor.velocity) == list(state.rotor_speeds)
        assert list(motor.effort) == [params.rotor_thrust(w) for w in state.rotor_speeds] and not motor.position
