# Builds the tf2_msgs messages rgbd-rbf ships (`make ros`, rgbd_rbf.ros.build_interfaces) with
# the ROS 2 wheels' rosidl generators; the .msg files sit beside this file (copied to msg/).
cmake_minimum_required(VERSION 3.16)
project(tf2_msgs)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(geometry_msgs REQUIRED)

rosidl_generate_interfaces(${PROJECT_NAME}
  msg/TF2Error.msg msg/TFMessage.msg
  DEPENDENCIES geometry_msgs
)

# The wheels' exported Python targets name the include folders of the machine that built them
# (/opt/python/...); point them at this interpreter's, or CMake refuses the missing folders.
find_package(Python3 REQUIRED COMPONENTS Interpreter Development NumPy)
get_directory_property(_imported IMPORTED_TARGETS)
foreach(_target IN LISTS _imported)
  if(_target MATCHES "__rosidl_generator_py$")
    set_property(TARGET ${_target} PROPERTY INTERFACE_INCLUDE_DIRECTORIES
      "${Python3_INCLUDE_DIRS};${Python3_NumPy_INCLUDE_DIRS}")
  endif()
endforeach()

ament_export_dependencies(rosidl_default_runtime)
ament_package()
