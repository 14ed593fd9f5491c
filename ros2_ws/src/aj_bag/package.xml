<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypelevel="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>aj_bag</name>
  <version>0.1.0</version>
  <description>Bags: the MCAP writer, reader, verifier and reindexer, the recorder node and bag replay.</description>
  <maintainer email="maintainers@actor-judge.invalid">Actor-Judge developers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>aj_msgs</exec_depend>
  <exec_depend>aj_ros</exec_depend>
  <exec_depend>rosbag2_storage_mcap</exec_depend>
  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
