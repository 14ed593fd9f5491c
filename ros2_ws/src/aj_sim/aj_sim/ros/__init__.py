"""The env's ROS layer: the env node (`env_node`, `ros2 run aj_sim env`) and its own messages
(`convert`). The only modules of aj_sim that import rclpy or message types."""
