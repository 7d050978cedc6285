# The ROS 2 wheels from PyPI export <pkg>::<pkg>__rosidl_generator_py targets whose include directories name the
# Python of the machine that built the wheels (/opt/python/cp311-cp311/include/python3.11), absent here: CMake stops
# at generate time.  Point them at this Python's include directory instead.
find_package(Python3 REQUIRED COMPONENTS Interpreter Development.Module)

macro(aerostat_fix_wheel_targets)
  foreach(dep ${ARGN})
    if(NOT TARGET ${dep}::${dep}__rosidl_generator_py)
      find_package(${dep} REQUIRED)
    endif()
    if(TARGET ${dep}::${dep}__rosidl_generator_py)
      set_target_properties(${dep}::${dep}__rosidl_generator_py PROPERTIES
        INTERFACE_INCLUDE_DIRECTORIES "${Python3_INCLUDE_DIRS}")
    endif()
  endforeach()
endmacro()
