"""Hexacopter control: the cascaded controller and allocation (pure Python) and its ROS 2 node.

The core works in world NED and body FRD with scalar-first quaternions, like hexa_dynamics.
"""
