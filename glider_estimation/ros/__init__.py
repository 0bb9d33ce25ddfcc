"""The estimator node: ROS shell of glider_estimation.estimator."""
