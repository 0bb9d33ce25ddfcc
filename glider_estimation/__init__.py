"""glider_estimation: parameter-adaptive flow-gradient filter (core, no ROS)."""
