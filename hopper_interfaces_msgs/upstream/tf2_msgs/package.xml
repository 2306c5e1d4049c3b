<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>tf2_msgs</name>
  <version>0.36.0</version>
  <description>The TF messages of ROS 2 Jazzy's geometry2, rebuilt here from their upstream
    definitions because no tf2_msgs wheel exists on PyPI. Same package, type and field names,
    so its type hash is the upstream one and every ROS 2 tool treats /tf as TF. Built by
    `make setup` only when no tf2_msgs is importable.</description>
  <maintainer email="hopper-dev@example.com">hopper developers</maintainer>
  <license>BSD-3-Clause</license>

  <buildtool_depend>ament_cmake</buildtool_depend>
  <buildtool_depend>rosidl_default_generators</buildtool_depend>

  <depend>builtin_interfaces</depend>
  <depend>geometry_msgs</depend>

  <exec_depend>rosidl_default_runtime</exec_depend>
  <member_of_group>rosidl_interface_packages</member_of_group>

  <export>
    <build_type>ament_cmake</build_type>
  </export>
</package>
