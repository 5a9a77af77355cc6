<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>stig_bringup</name>
  <version>0.2.0</version>
  <description>Bringup of the stig-swarm graph: the spawner, a launch file, the in-process engine, the Table 1 study, the benchmark, plots and recordings.</description>
  <maintainer email="stig-swarm@users.noreply.github.com">stig-swarm developers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>stig_interfaces_py</exec_depend>
  <exec_depend>stig_signal_world</exec_depend>
  <exec_depend>stig_swarm_drone</exec_depend>
  <exec_depend>stig_fire_sim</exec_depend>
  <exec_depend>stig_mission</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>launch</exec_depend>
  <exec_depend>launch_ros</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-tqdm</exec_depend>
  <!-- The recording, the animation and the live view: the message types they serve (RViz
       reads them), Pillow for the GIF; rosbags, mcap, mcap-ros2-support and foxglove-sdk
       come from PyPI with the bringup extra (pip install 'stig-swarm[bringup]'). -->
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>visualization_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>python3-pil</exec_depend>
  <test_depend>python3-pytest</test_depend>
  <test_depend>python3-websockets</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
