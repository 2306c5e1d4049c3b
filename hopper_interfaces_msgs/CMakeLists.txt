cmake_minimum_required(VERSION 3.16)
project(hopper_interfaces_msgs)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(std_msgs REQUIRED)
find_package(geometry_msgs REQUIRED)
find_package(Python3 REQUIRED COMPONENTS Interpreter Development.Module NumPy)

# The PyPI wheels export <pkg>__rosidl_generator_py targets that carry the wheel build
# host's Python include path (/opt/python/...); CMake's generate step fails on it.
# Point them at this machine's Python and NumPy headers instead (see shared recipe).
foreach(dep builtin_interfaces std_msgs geometry_msgs)
  if(TARGET ${dep}::${dep}__rosidl_generator_py)
    set_target_properties(${dep}::${dep}__rosidl_generator_py PROPERTIES
      INTERFACE_INCLUDE_DIRECTORIES "${Python3_INCLUDE_DIRS};${Python3_NumPy_INCLUDE_DIRS}")
  endif()
endforeach()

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
