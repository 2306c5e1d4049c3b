# The PyPI wheels export <pkg>__rosidl_generator_py targets that carry the wheel build
# host's Python include path (/opt/python/...); CMake's generate step fails on it.
# Point them at this machine's Python and NumPy headers instead (shared by every
# interface package built here).
find_package(Python3 REQUIRED COMPONENTS Interpreter Development.Module NumPy)
foreach(dep builtin_interfaces std_msgs geometry_msgs)
  if(TARGET ${dep}::${dep}__rosidl_generator_py)
    set_target_properties(${dep}::${dep}__rosidl_generator_py PROPERTIES
      INTERFACE_INCLUDE_DIRECTORIES "${Python3_INCLUDE_DIRS};${Python3_NumPy_INCLUDE_DIRS}")
  endif()
endforeach()
