cmake_minimum_required(VERSION 3.8)
project(grasp_quality_msgs)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(std_msgs REQUIRED)
find_package(geometry_msgs REQUIRED)
find_package(sensor_msgs REQUIRED)
find_package(shape_msgs REQUIRED)
find_package(action_msgs REQUIRED)

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/Contact.msg"
  "msg/Measure.msg"
  "msg/GraspQuality.msg"
  "msg/GraspRequest.msg"
  "msg/SearchRecord.msg"
  "msg/SearchProgress.msg"
  "srv/EvaluateGrasp.srv"
  "srv/RegisterObject.srv"
  "action/SearchGrasps.action"
  DEPENDENCIES std_msgs geometry_msgs sensor_msgs shape_msgs action_msgs
)

ament_export_dependencies(rosidl_default_runtime)
ament_package()
