"""aj_ros.node_qos.unmatched_readers: graph entries against matched endpoints, over real DDS
(loopback, a ROS_DOMAIN_ID of its own), counting only the readers a profile can reach."""

import time

import pytest

import rclpy  # noqa: E402  (missing rclpy fails the module: these tests need it)
from rclpy.context import Context  # noqa: E402
from rclpy.executors import SingleThreadedExecutor  # noqa: E402
from geometry_msgs.msg import Vector3Stamped  # noqa: E402

from aj_ros import node_qos as qos  # noqa: E402

pytestmark = pytest.mark.usefixtures('ros_domain')


class Unmatched:
    """A publisher stand-in that has matched nobody: `unmatched_readers` then counts every
    reader the graph knows that the profile can reach."""

    def __init__(self, topic_name):
        self.topic_name = topic_name

    def get_subscription_count(self):
        return 0


def test_counts_known_compatible_readers_until_they_match():
    context = Context()
    rclpy.init(context=context)
    try:
        writer = rclpy.create_node('writer', context=context)
        reader = rclpy.create_node('reader', context=context)
        executor = SingleThreadedExecutor(context=context)
        executor.add_node(writer)
        executor.add_node(reader)
        pub = qos.publisher(writer, Vector3Stamped, '/probe', qos.SENSOR_PUB)
        # One reader a volatile publisher reaches, one it never can (it asks for history).
        qos.subscription(reader, Vector3Stamped, '/probe', lambda msg: None, qos.SENSOR)
        qos.subscription(reader, Vector3Stamped, '/probe', lambda msg: None, qos.LATCHED)

        deadline = time.monotonic() + 30.0
        while len(writer.get_subscriptions_info_by_topic('/probe')) < 2:
            assert time.monotonic() < deadline, 'the writer never saw both readers'
            executor.spin_once(timeout_sec=0.05)
        probe = Unmatched('/probe')
        assert qos.unmatched_readers(writer, probe, qos.SENSOR_PUB) == 1
        assert qos.unmatched_readers(writer, probe, qos.LATCHED) == 2
        assert qos.unmatched_readers(writer, Unmatched('/other'), qos.SENSOR_PUB) == 0

        while qos.unmatched_readers(writer, pub, qos.SENSOR_PUB):
            assert time.monotonic() < deadline, 'the compatible reader never matched'
            executor.spin_once(timeout_sec=0.05)
        assert pub.get_subscription_count() == 1
    finally:
        rclpy.shutdown(context=context)
