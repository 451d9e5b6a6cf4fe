find_package(PkgConfig REQUIRED)
pkg_check_modules(ODE REQUIRED IMPORTED_TARGET ode)
find_package(OpenCV REQUIRED COMPONENTS core imgproc aruco calib3d imgcodecs)

# The marker detector, OpenCV only: the simulator's camera and the ROS backend's camera source use it.
add_library(lfd_perception perception/src/markers.cpp)
target_include_directories(lfd_perception PUBLIC perception/include ${OpenCV_INCLUDE_DIRS})
target_link_libraries(lfd_perception PUBLIC Eigen3::Eigen opencv_core opencv_aruco lfd_core PRIVATE opencv_imgproc)

add_library(lfd_sim
  src/world.cpp
  src/teacher.cpp
  src/experiment.cpp
  src/experiment_cli.cpp
  src/study.cpp
  src/plots.cpp
  src/camera.cpp
  src/sim_backend.cpp
)
target_include_directories(lfd_sim PUBLIC include)
# Debian's ODE is built in double precision (pkg-config --variable=precision ode: dDOUBLE).
target_compile_definitions(lfd_sim PUBLIC dDOUBLE)
target_link_libraries(lfd_sim PUBLIC lfd_core lfd_perception PkgConfig::ODE ${OpenCV_LIBS})
target_include_directories(lfd_sim PRIVATE ${OpenCV_INCLUDE_DIRS})
target_link_libraries(lfd_sim PUBLIC Threads::Threads)
lfd_use_pch(lfd_sim)

add_executable(lfd-experiment cli/lfd_experiment.cpp)
target_link_libraries(lfd-experiment PRIVATE lfd_sim)
add_executable(lfd-study cli/lfd_study.cpp)
target_link_libraries(lfd-study PRIVATE lfd_sim)
lfd_use_pch(lfd-experiment lfd-study)
