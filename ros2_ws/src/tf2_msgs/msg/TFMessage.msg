# The transforms of one /tf publication (the standard ROS 2 interface tf2_msgs/msg/TFMessage,
# same definition; built here because the pip-wheel ROS install has no tf2_msgs).
geometry_msgs/TransformStamped[] transforms
