<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>glider_sim</name>
  <version>0.1.0</version>
  <description>
    8-DOF underwater glider simulator in unsteady, nonuniform currents, with a
    trim-based feedforward/feedback controller and an unscented filter that
    estimates flow gradients (packages glider_sim, glider_control, glider_estimation).
  </description>
  <maintainer email="glider_sim@example.com">glider_sim maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>launch</exec_depend>
  <exec_depend>launch_ros</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-numba</exec_depend>
  <exec_depend>python3-xarray</exec_depend>
  <exec_depend>python3-netcdf4</exec_depend>
  <exec_depend>python3-pandas</exec_depend>
  <!-- from PyPI, pinned in requirements.txt (no rosdep keys): rosbags, gsw (TEOS-10), dbdreader, gliderflight,
       foxglove-sdk (the live view) -->

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
