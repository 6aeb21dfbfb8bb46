<?xml version="1.0"?>
<package format="2">
  <name>multilevel_mapping</name>
  <version>0.1.0</version>
  <description>
    Leader-follower multi-robot mapping and Monte Carlo localization in buildings with several
    levels joined by ramps: a simulator, the robots' pipelines and a base station that merges
    their per-level maps.
  </description>
  <maintainer email="maintainers@multilevel-mapping.org">multilevel_mapping maintainers</maintainer>
  <license>BSD-3-Clause</license>

  <buildtool_depend>catkin</buildtool_depend>

  <build_depend>message_generation</build_depend>
  <build_depend>eigen</build_depend>
  <build_depend>yaml-cpp</build_depend>
  <build_export_depend>message_runtime</build_export_depend>
  <exec_depend>message_runtime</exec_depend>

  <depend>roscpp</depend>
  <depend>rosgraph_msgs</depend>
  <depend>std_msgs</depend>
  <depend>std_srvs</depend>
  <depend>nav_msgs</depend>
  <depend>sensor_msgs</depend>
  <depend>geometry_msgs</depend>
  <depend>tf2</depend>
  <depend>tf2_ros</depend>

  <test_depend>rostest</test_depend>
  <test_depend>gtest</test_depend>
</package>
