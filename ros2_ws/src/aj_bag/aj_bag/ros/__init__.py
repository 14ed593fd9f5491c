"""The bags' ROS layer: the recorder node (`recorder_node`, `ros2 run aj_bag recorder`), replay
(`replay`, `ros2 run aj_bag replay`, `aj replay`) and their QoS rules (`qos`). The only modules
of aj_bag that import rclpy; the bag library they write and read with (`aj_bag.bag`) is pure."""
