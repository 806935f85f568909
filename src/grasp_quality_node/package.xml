<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>grasp_quality_node</name>
  <version>0.1.0</version>
  <description>Grasp analysis after Miller and Allen (1999): the ROS-free core library grasp_quality and the ROS 2 nodes grasp_analyzer and grasp_search.</description>
  <maintainer email="grasp-quality@example.org">grasp quality suite</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>visualization_msgs</exec_depend>
  <exec_depend>grasp_quality_msgs</exec_depend>
  <exec_depend>hand_description</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <!-- trimesh, python-fcl, yourdfpy, rosbags: pip (requirements-core.txt); no rosdep keys -->

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
