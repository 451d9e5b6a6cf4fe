# The ROS message and service types that Debian 12 does not package (PR2_FACTS.md §4), generated from
# their published definitions in server/ros/msg/ with Debian's gencpp at build time. Their MD5 sums
# match the robot's (checked in tests/ros). Defines the interface target lfd_ros_messages.
find_program(LFD_PYTHON3 python3 PATHS /usr/bin NO_DEFAULT_PATH REQUIRED)  # Debian's, not a shim
set(LFD_GENCPP /usr/lib/gencpp/gen_cpp.py)
if(NOT EXISTS ${LFD_GENCPP})
  message(FATAL_ERROR "gencpp not found at ${LFD_GENCPP}: run setup.sh (package python3-gencpp)")
endif()
set(LFD_ROS_MSG_DIR ${CMAKE_CURRENT_LIST_DIR}/msg)
set(LFD_ROS_GEN_DIR ${CMAKE_BINARY_DIR}/ros_messages/include)
file(GLOB LFD_ROS_DEFS RELATIVE ${LFD_ROS_MSG_DIR} ${LFD_ROS_MSG_DIR}/*/*.msg ${LFD_ROS_MSG_DIR}/*/*.srv)
set(LFD_ROS_HEADERS "")
foreach(def ${LFD_ROS_DEFS})
  get_filename_component(pkg ${def} DIRECTORY)
  get_filename_component(name ${def} NAME_WE)
  set(header ${LFD_ROS_GEN_DIR}/${pkg}/${name}.h)
  # A package's own messages may use each other (AlvarMarkers holds AlvarMarker).
  file(GLOB pkg_defs ${LFD_ROS_MSG_DIR}/${pkg}/*.msg)
  add_custom_command(
    OUTPUT ${header}
    COMMAND ${LFD_PYTHON3} ${LFD_GENCPP} ${LFD_ROS_MSG_DIR}/${def} -I${pkg}:${LFD_ROS_MSG_DIR}/${pkg}
            -Istd_msgs:/usr/share/std_msgs/msg -Igeometry_msgs:/usr/share/geometry_msgs/msg
            -p ${pkg} -o ${LFD_ROS_GEN_DIR}/${pkg} -e /usr/share/gencpp
    DEPENDS ${LFD_ROS_MSG_DIR}/${def} ${pkg_defs}
    COMMENT "gencpp ${pkg}/${name}")
  list(APPEND LFD_ROS_HEADERS ${header})
endforeach()
add_custom_target(lfd_ros_messages_gen DEPENDS ${LFD_ROS_HEADERS})
add_library(lfd_ros_messages INTERFACE)
add_dependencies(lfd_ros_messages lfd_ros_messages_gen)
target_include_directories(lfd_ros_messages INTERFACE ${LFD_ROS_GEN_DIR})

find_package(roscpp REQUIRED)
foreach(p std_msgs std_srvs sensor_msgs geometry_msgs trajectory_msgs)
  find_package(${p} REQUIRED)
endforeach()
# tf2_ros's CMake config pulls in catkin (through actionlib) and its Python: the libraries directly.
find_library(LFD_TF2_ROS tf2_ros REQUIRED)
find_library(LFD_TF2 tf2 REQUIRED)
target_include_directories(lfd_ros_messages INTERFACE ${roscpp_INCLUDE_DIRS})
target_link_libraries(lfd_ros_messages INTERFACE ${roscpp_LIBRARIES} ${LFD_TF2_ROS} ${LFD_TF2})
