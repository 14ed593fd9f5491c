"""Echo node for test_workspace: republishes every aj_msgs message it gets, `in/X` -> `out/X`."""

import sys

import aj_msgs.msg
import rclpy
from rclpy.executors import ExternalShutdownException

TYPES = ('PrimitiveCommand', 'StepEvent', 'EpisodeSummary', 'OptionChoice', 'JudgeVerdict')


def main() -> int:
    rclpy.init(args=sys.argv)
    node = rclpy.create_node('aj_msg_echo')
    for name in TYPES:
        msg_type = getattr(aj_msgs.msg, name)
        pub = node.create_publisher(msg_type, f'out/{name}', 10)
        node.create_subscription(msg_type, f'in/{name}', pub.publish, 10)
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == '__main__':
    sys.exit(main())
