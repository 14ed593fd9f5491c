<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypelevel="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>aj_vocab</name>
  <version>0.1.0</version>
  <description>The vocabulary and records every actor-judge package shares: directions, levels, seeding, float32 rounding, Observation, StepInfo, Proposal, Verdict. Pure Python, no rclpy.</description>
  <maintainer email="maintainers@actor-judge.invalid">Actor-Judge developers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
