cmake_minimum_required(VERSION 3.16)
project(msv_planner_msgs NONE)
# rosidl generators compile C/C++ type support; enable the languages explicitly.
enable_language(C CXX)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(action_msgs REQUIRED)
find_package(geometry_msgs REQUIRED)
find_package(shape_msgs REQUIRED)
find_package(trajectory_msgs REQUIRED)

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/ErrorCodes.msg"
  "srv/ComputeDistance.srv"
  "srv/ComputeGeodesic.srv"
  "srv/EditScene.srv"
  "action/Plan.action"
  DEPENDENCIES action_msgs geometry_msgs shape_msgs trajectory_msgs
)

# The ROS wheels from PyPI export imported targets whose INTERFACE_INCLUDE_DIRECTORIES point at
# /opt/python/cp311-cp311/... (the wheels' build container). Generation then fails with
# "includes non-existent path". Drop those entries and add this interpreter's Python and NumPy
# include directories instead. See docs/build.md.
find_package(Python3 REQUIRED COMPONENTS Interpreter Development NumPy)
set(_msv_fixed_targets "")
get_directory_property(_msv_imported IMPORTED_TARGETS)
foreach(_target ${_msv_imported})
  get_target_property(_dirs ${_target} INTERFACE_INCLUDE_DIRECTORIES)
  if(_dirs AND "${_dirs}" MATCHES "/opt/python/")
    set(_kept "")
    foreach(_dir ${_dirs})
      if(NOT _dir MATCHES "^/opt/python/")
        list(APPEND _kept "${_dir}")
      endif()
    endforeach()
    list(APPEND _kept ${Python3_INCLUDE_DIRS} ${Python3_NumPy_INCLUDE_DIRS})
    set_target_properties(${_target} PROPERTIES INTERFACE_INCLUDE_DIRECTORIES "${_kept}")
    list(APPEND _msv_fixed_targets ${_target})
  endif()
endforeach()
message(STATUS "msv_planner_msgs: fixed include dirs of: ${_msv_fixed_targets}")

ament_export_dependencies(rosidl_default_runtime)
ament_package()
