"""Echo node for test_workspace: republishes every aj_msgs message it gets, `in/X` -> `out/X`.
Started and stopped like every node of ours (aj_ros.node_main.run)."""

import sys

import aj_msgs.msg
from rclpy.node import Node

from aj_ros import node_main

TYPES = ('PrimitiveCommand', 'StepEvent', 'EpisodeSummary', 'OptionChoice', 'JudgeVerdict')


class Echo(Node):
    def __init__(self):
        super().__init__('aj_msg_echo')
        for name in TYPES:
            msg_type = getattr(aj_msgs.msg, name)
            pub = self.create_publisher(msg_type, f'out/{name}', 10)
            self.create_subscription(msg_type, f'in/{name}', pub.publish, 10)


if __name__ == '__main__':
    node_main.run(Echo, sys.argv, executor='single')
