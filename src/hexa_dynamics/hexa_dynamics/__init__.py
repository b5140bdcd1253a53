"""Hexacopter dynamics: the physics core (pure Python, no ROS) and its ROS 2 node.

The core works in world NED and body FRD, with scalar-first quaternions (q0, q1, q2, q3),
as the seed paper does; the node converts to ROS frames at its boundary.
"""
