"""glider_control: trim solver, feedback and mission logic for the glider (core, no ROS)."""
