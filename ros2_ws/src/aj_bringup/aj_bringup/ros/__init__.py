"""The supervisor's ROS layer: the runner node that counts a graph run (`runner`). The only
module of aj_bringup that imports rclpy or message types; the supervisor itself (graph, procs)
starts and watches node processes without them."""
