<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypelevel="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>aj_bringup</name>
  <version>0.1.0</version>
  <description>Graph supervisor, batch runner, experiments, sweeps, benchmarks, presets and the aj command line.</description>
  <maintainer email="maintainers@actor-judge.invalid">Actor-Judge developers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>aj_msgs</exec_depend>
  <exec_depend>aj_vocab</exec_depend>
  <exec_depend>aj_ros</exec_depend>
  <exec_depend>aj_sim</exec_depend>
  <exec_depend>aj_agent</exec_depend>
  <exec_depend>aj_judge</exec_depend>
  <exec_depend>aj_bag</exec_depend>
  <exec_depend>aj_analysis</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
