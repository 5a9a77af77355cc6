<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>stig_swarm_drone</name>
  <version>0.2.0</version>
  <description>Stigmergic drones: the PSO controller with the signal-gradient repulsor (paper eqs. 1-5), the firefighting modes, drone nodes and their host process (with its field shard, from stig_signal_world).</description>
  <maintainer email="stig-swarm@users.noreply.github.com">stig-swarm developers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>stig_interfaces_py</exec_depend>
  <exec_depend>stig_signal_world</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
