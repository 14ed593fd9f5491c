"""The ROS node infrastructure every node package shares: the entry point, parameter
declaration and one-line refusals, executors (`node_main`), every QoS profile (`node_qos`) and
the messages of the shared records (`record_msgs`). Imports rclpy and messages; no core module
imports it."""
