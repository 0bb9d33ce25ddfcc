"""Test-wide ROS isolation, set before any test module imports rclpy.

DDS traffic stays on this host, and each pytest run gets its own domain id
(1..101, from the pid) so parallel runs on one machine do not see each other.
"""
import os

os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
os.environ.setdefault('ROS_DOMAIN_ID', str(1 + os.getpid() % 101))
