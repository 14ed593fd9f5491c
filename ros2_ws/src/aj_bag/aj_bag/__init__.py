"""Bags: the MCAP writer, reader, verifier and reindexer (`bag`, on the record scanner
`bag_scan`), the recorder node (`recorder_node`), replay (`replay`) and their QoS rules (`qos`).
`bag` and `bag_scan` are plain Python; the nodes and `qos` import rclpy."""
