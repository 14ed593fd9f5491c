"""Bags: the MCAP writer, reader, verifier and reindexer (`bag`, on the record scanner
`bag_scan`), plain Python; the recorder node and replay, which import rclpy, in `aj_bag.ros`
(their QoS rules are aj_ros.bag_qos)."""
