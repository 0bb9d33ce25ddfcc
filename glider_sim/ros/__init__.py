"""ROS 2 shells of the core: message conversions, the simulator node, the recorder, how a node runs."""
