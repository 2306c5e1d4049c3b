cmake_minimum_required(VERSION 3.16)
project(tf2_msgs)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(builtin_interfaces REQUIRED)
find_package(geometry_msgs REQUIRED)
include(${CMAKE_CURRENT_LIST_DIR}/../../cmake/wheel_python_fixup.cmake)

# The two messages of upstream tf2_msgs (Jazzy). Its services and its LookupTransform
# action are left out: nothing here serves or calls them.
rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/TF2Error.msg"
  "msg/TFMessage.msg"
  DEPENDENCIES builtin_interfaces geometry_msgs
)

ament_export_dependencies(rosidl_default_runtime)
ament_package()
