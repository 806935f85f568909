"""ROS 2 layer of the grasp quality suite: message conversion, parameters, topics, services."""
