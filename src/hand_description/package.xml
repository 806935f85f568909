<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>hand_description</name>
  <version>0.1.0</version>
  <description>Hand models (URDF plus grasp profile: Barrett BH8, DLR hand) and objects (mesh plus YAML: telephone handset) for the grasp quality suite.</description>
  <maintainer email="grasp-quality@example.org">grasp quality suite</maintainer>
  <license>Apache-2.0</license>

  <buildtool_depend>ament_cmake</buildtool_depend>

  <export>
    <build_type>ament_cmake</build_type>
  </export>
</package>
