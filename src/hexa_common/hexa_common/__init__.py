"""What the simulator, the controller and the bench share, so that neither needs the other.

`hexa_common.core` is pure Python + numpy (no rclpy): the vehicle description, rotations
(scalar-first quaternions), frames, parameter specs and exact linear algebra. `hexa_common.ros`
is the node toolkit: conversions at the message boundary, CDR layouts, QoS, parameters,
executor, signals, diagnostics and private test domains.
"""
