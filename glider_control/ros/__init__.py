"""The controller node: ROS shell of glider_control.controller."""
