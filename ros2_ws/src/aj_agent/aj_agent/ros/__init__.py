"""The agents' ROS layer: the five agent nodes (`random_node`, `flat_node`, `tactician_node`,
`strategist_node`, `root_node`; `ros2 run aj_agent <name>`), their shared plumbing
(`node_common`) and the agent's own messages (`convert`). The only modules of aj_agent that
import rclpy or message types; the drivers they wrap (`aj_agent.sync`) are pure."""
