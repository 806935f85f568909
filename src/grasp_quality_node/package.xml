<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>grasp_quality_node</name>
  <version>0.1.0</version>
  <description>Grasp analysis after Miller and Allen (1999): the ROS-free core library grasp_quality and the ROS 2 nodes grasp_analyzer, grasp_search and grasp_search_server.</description>
  <maintainer email="grasp-quality@example.org">grasp quality suite</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>shape_msgs</exec_depend>
  <exec_depend>visualization_msgs</exec_depend>
  <exec_depend>action_msgs</exec_depend>
  <exec_depend>grasp_quality_msgs</exec_depend>
  <exec_depend>hand_description</exec_depend>

  <!-- every imported non-ROS module, by its rosdep key (rosdistro rosdep/python.yaml);
       `rosdep install from-paths src ignore-src -y` installs them (options with two dashes) -->
  <exec_depend>python3-numpy</exec_depend>        <!-- numpy -->
  <exec_depend>python3-scipy</exec_depend>        <!-- scipy (Qhull, linprog) -->
  <exec_depend>python3-yaml</exec_depend>         <!-- yaml -->
  <exec_depend>python3-lxml</exec_depend>         <!-- lxml (URDF parsing via yourdfpy) -->
  <exec_depend>python3-matplotlib</exec_depend>   <!-- matplotlib, mpl_toolkits (figures) -->
  <exec_depend>python3-trimesh-pip</exec_depend>  <!-- trimesh -->
  <exec_depend>python-fcl-pip</exec_depend>       <!-- fcl (python-fcl) -->
  <exec_depend>python3-yourdfpy-pip</exec_depend> <!-- yourdfpy -->
  <exec_depend>xacro</exec_depend>                 <!-- hands shipped as .urdf.xacro -->
  <exec_depend>python3-rosbags-pip</exec_depend>  <!-- rosbags -->
  <exec_depend>python3-collada</exec_depend>      <!-- collada (pycollada: trimesh reads .dae) -->
  <exec_depend>launch_ros</exec_depend>           <!-- launch/*.launch.xml -->
  <exec_depend>launch_xml</exec_depend>
  <!-- ruamel.yaml.clib: optional, rosbags' YAML (the bag's metadata.yaml) about 3 x faster with
       it; python3-ruamel.yaml brings it on Debian and Ubuntu, pip installs it with
       pip install ruamel.yaml.clib==0.2.15 (requirements-core.txt pins it) -->
  <!-- mcap (the stream reader of bags.read_unfinished_mcap, grasp_search recover): no rosdep
       key exists (only mcap-ros2-support); install it with pip: pip install mcap==1.6.0
       (requirements-core.txt pins it) -->

  <test_depend>python3-pytest</test_depend>
  <test_depend>python3-pytest-timeout</test_depend>
  <!-- the lint tests (test/test_lint.py) also need ruff and import-linter at the versions
       requirements-core.txt pins (formatting changes between ruff versions): pip, no key -->

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
