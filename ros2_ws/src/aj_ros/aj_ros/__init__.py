"""The ROS node infrastructure every node package shares: the entry point, parameter
declaration and one-line refusals, executors (`node_main`) and every QoS profile (`node_qos`).
Imports rclpy; no core module imports it."""
