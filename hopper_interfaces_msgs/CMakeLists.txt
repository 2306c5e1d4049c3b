cmake_minimum_required(VERSION 3.16)
project(hopper_interfaces_msgs)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(std_msgs REQUIRED)
find_package(geometry_msgs REQUIRED)
include(${CMAKE_CURRENT_LIST_DIR}/cmake/wheel_python_fixup.cmake)

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/TipState.msg"
  "msg/GoalDistance.msg"
  "msg/RotorCommand.msg"
  "msg/RotorState.msg"
  "msg/AsmState.msg"
  "msg/TrialStatus.msg"
  "msg/TrialMetrics.msg"
  DEPENDENCIES std_msgs geometry_msgs
)

ament_export_dependencies(rosidl_default_runtime)
ament_package()
