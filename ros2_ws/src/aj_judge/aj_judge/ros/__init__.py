"""The judge's ROS layer: the judge node (`judge_node`, `ros2 run aj_judge judge`), one
executable for every level. The only module of aj_judge that imports rclpy or message types."""
