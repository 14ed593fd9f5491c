"""Bags: the MCAP writer, reader, verifier and reindexer (`bag`, on the record scanner
`bag_scan`), plain Python; the recorder node, replay and their QoS rules, which import rclpy,
in `aj_bag.ros`."""
