cmake_minimum_required(VERSION 3.8)
project(tf2_msgs)

# Only TFMessage, the type of /tf: the pip-wheel ROS 2 Jazzy has no tf2_msgs package, and
# viewers (Foxglove, RViz) read transforms from /tf as tf2_msgs/msg/TFMessage. The definition
# is the standard one, so the type is the same on the wire as a full ROS install's.
find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(geometry_msgs REQUIRED)

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/TFMessage.msg"
  DEPENDENCIES geometry_msgs
)

ament_export_dependencies(rosidl_default_runtime)
ament_package()
