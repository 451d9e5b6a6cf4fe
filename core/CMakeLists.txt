add_library(lfd_core
  src/robot_model.cpp
  src/task_space.cpp
  src/dtw.cpp
  src/promp.cpp
  src/precision.cpp
  src/correction.cpp
  src/controller.cpp
  src/demonstration.cpp
  src/skill.cpp
  src/learn.cpp
  src/config.cpp
  src/synthetic.cpp
  src/model_loop.cpp
  src/realtime.cpp
  src/command.cpp
  src/objects.cpp
  src/session.cpp
  src/cli.cpp
  src/json.cpp
)
target_include_directories(lfd_core PUBLIC include ${urdfdom_INCLUDE_DIRS} ${orocos_kdl_INCLUDE_DIRS})
target_link_libraries(lfd_core PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json ${urdfdom_LIBRARIES} ${orocos_kdl_LIBRARIES})
# The project's URDF and default config, so tools and tests find them without a search path.
target_compile_definitions(lfd_core PUBLIC
  LFD_DEFAULT_URDF="${CMAKE_CURRENT_SOURCE_DIR}/urdf/pr2.urdf"
  LFD_DEFAULT_CONFIG="${CMAKE_CURRENT_SOURCE_DIR}/config/lfd.json")
if(LFD_PCH)
  target_precompile_headers(lfd_core PRIVATE ${LFD_PCH_HEADERS})
endif()

add_executable(lfd-synthetic cli/lfd_synthetic.cpp)
target_link_libraries(lfd-synthetic PRIVATE lfd_core)
lfd_use_pch(lfd-synthetic)
