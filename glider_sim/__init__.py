"""glider_sim: 8-DOF underwater glider dynamics in unsteady, nonuniform currents (core, no ROS)."""
