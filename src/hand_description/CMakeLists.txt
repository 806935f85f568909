cmake_minimum_required(VERSION 3.8)
project(hand_description NONE)

find_package(ament_cmake REQUIRED)

# Hands (URDF + grasp profile) and objects (mesh + YAML), found by id through the ament index:
# share/hand_description/hands/<id>/ and share/hand_description/objects/<id>/
install(DIRECTORY hands objects DESTINATION share/${PROJECT_NAME})

ament_package()
