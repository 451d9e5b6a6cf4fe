find_package(Boost 1.74 REQUIRED)
find_package(OpenSSL REQUIRED)  # HTTPS/WSS (--tls-cert/--tls-key), through Asio's SSL streams
find_package(PkgConfig REQUIRED)
pkg_check_modules(SPEECH REQUIRED pocketsphinx sphinxbase espeak-ng samplerate)
# Debian's sphinxbase.pc names /usr/include/sphinxbase, which does not exist (the headers are under the
# multiarch directory): keep only the include directories that do.
set(LFD_SPEECH_INCLUDES "")
foreach(d ${SPEECH_INCLUDE_DIRS})
  if(EXISTS ${d})
    list(APPEND LFD_SPEECH_INCLUDES ${d})
  endif()
endforeach()

# Speech (recognition, synthesis, dictation, the recogniser's process): core's grammar and the speech
# packages only, so that lfd-recognizer carries no server nor simulator.
# The word classifier runs its speech embedding with OpenCV's dnn module (server/speech/README.md).
find_package(OpenCV REQUIRED COMPONENTS core dnn)
add_library(lfd_speech src/speech.cpp src/adapt.cpp src/dictation.cpp src/recognizer_process.cpp src/word_classifier.cpp)
target_include_directories(lfd_speech PUBLIC include)
target_include_directories(lfd_speech PRIVATE ${LFD_SPEECH_INCLUDES} ${OpenCV_INCLUDE_DIRS})
target_link_libraries(lfd_speech PUBLIC lfd_core PRIVATE ${SPEECH_LIBRARIES} opencv_core opencv_dnn)
target_compile_definitions(lfd_speech PRIVATE LFD_WORD_MODEL_DIR="${CMAKE_CURRENT_SOURCE_DIR}/speech")
# Each dictation's recogniser runs in a process of its own (lfd/server/recognizer_process.hpp).
add_executable(lfd-recognizer src/recognizer_main.cpp)
target_link_libraries(lfd-recognizer PRIVATE lfd_speech)
target_compile_definitions(lfd_speech PRIVATE LFD_RECOGNIZER_EXE="$<TARGET_FILE:lfd-recognizer>")

# The paced control loop (ControlLoop), shared by the server and lfd-sim-ros.
add_library(lfd_loop src/loop.cpp)
target_include_directories(lfd_loop PUBLIC include)
target_link_libraries(lfd_loop PUBLIC lfd_core Threads::Threads)

# The REST API's bodies (server/api/schemas.json) compiled in: GET /api/v1/openapi.json serves them.
file(READ ${CMAKE_CURRENT_SOURCE_DIR}/api/schemas.json LFD_API_SCHEMAS)
configure_file(api/schemas.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/api_schemas.cpp @ONLY)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS api/schemas.json)
# http.cpp first: it is the longest file to compile (Beast's sessions for TCP and TLS: 75 s in Release,
# 170 s under the sanitizers), and make starts a target's files in this order, so the others compile
# beside it instead of after it.
add_library(lfd_server
  src/http.cpp
  ${CMAKE_CURRENT_BINARY_DIR}/api_schemas.cpp
  src/app.cpp
  src/speakers.cpp
  src/experiments.cpp
  src/guard.cpp
  src/named_objects.cpp
  src/package_files.cpp
  src/routes.cpp
  src/session_store.cpp
  src/skill_library.cpp
  src/simulator.cpp
  src/storage.cpp
  src/worker.cpp
  src/stream.cpp
  src/views.cpp
)
target_include_directories(lfd_server PUBLIC include)
target_link_libraries(lfd_server PUBLIC lfd_speech lfd_sim lfd_ros lfd_loop Boost::headers Threads::Threads OpenSSL::SSL OpenSSL::Crypto)
add_dependencies(lfd_server lfd-recognizer)  # whatever links the server can start dictations
lfd_use_pch(lfd_speech lfd-recognizer lfd_loop lfd_server)

# The ros backend and lfd-sim-ros (the simulated PR2 as a ROS robot): Debian's roscpp, plain CMake.
# Without ROS1 (no roscpp found, or -DLFD_ROS=OFF) everything else builds, and --backend ros is a clear
# error at start.
find_package(roscpp QUIET)
option(LFD_ROS "the ros backend, lfd-sim-ros and the ROS tests (needs ROS1's roscpp)" ${roscpp_FOUND})
if(LFD_ROS)
  include(ros/messages.cmake)
  add_library(lfd_ros src/ros_backend.cpp src/ros_config.cpp)
  # The camera source decodes and converts images (OpenCV) and finds the markers (lfd_perception).
  find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs)
  target_link_libraries(lfd_ros PUBLIC lfd_core PRIVATE lfd_perception lfd_ros_messages ${OpenCV_LIBS})
  add_executable(lfd-sim-ros src/sim_ros.cpp)
  target_link_libraries(lfd-sim-ros PRIVATE lfd_ros lfd_sim lfd_loop lfd_ros_messages)
  # ROS1's generated message headers use std::allocator<void>::rebind, which C++20 removed: the two
  # translation units that include them are C++17 (the project's headers they include are C++17 too).
  set_target_properties(lfd_ros lfd-sim-ros PROPERTIES CXX_STANDARD 17)
else()
  message(STATUS "ROS1 (roscpp) not found or LFD_ROS=OFF: building without the ros backend")
  add_library(lfd_ros src/ros_unavailable.cpp src/ros_config.cpp)
  target_link_libraries(lfd_ros PUBLIC lfd_core)
endif()
target_include_directories(lfd_ros PUBLIC include)
target_compile_definitions(lfd_ros PUBLIC LFD_DEFAULT_ROS_CONFIG="${CMAKE_CURRENT_SOURCE_DIR}/ros/pr2.json")

add_executable(lfd-transcribe src/transcribe.cpp)
target_link_libraries(lfd-transcribe PRIVATE lfd_server)

add_executable(lfd-server src/main.cpp)
target_link_libraries(lfd-server PRIVATE lfd_server)
target_compile_definitions(lfd-server PRIVATE LFD_WEB_DIST="${LFD_SOURCE_DIR}/web/dist")
lfd_use_pch(lfd-transcribe lfd-server)

# The dashboard: npm packages from the lock file, then Vite builds web/dist (served by lfd-server).
if(LFD_WEB)
find_program(NPM npm REQUIRED)
file(GLOB LFD_WEB_SOURCES ${LFD_SOURCE_DIR}/web/src/*)
list(REMOVE_ITEM LFD_WEB_SOURCES ${LFD_SOURCE_DIR}/web/src/api-types.ts)  # made by the build, from the API's description
add_custom_command(
  OUTPUT ${LFD_SOURCE_DIR}/web/dist/index.html
  COMMAND ${NPM} ci --no-audit --no-fund --loglevel=error
  COMMAND ${NPM} run build --silent
  WORKING_DIRECTORY ${LFD_SOURCE_DIR}/web
  DEPENDS ${LFD_SOURCE_DIR}/web/package-lock.json ${LFD_SOURCE_DIR}/web/index.html ${LFD_SOURCE_DIR}/web/vite.config.ts ${LFD_WEB_SOURCES}
          ${LFD_SOURCE_DIR}/web/scripts/api-types.mjs ${CMAKE_CURRENT_SOURCE_DIR}/api/schemas.json
  COMMENT "Building the dashboard (web/dist)")
add_custom_target(web ALL DEPENDS ${LFD_SOURCE_DIR}/web/dist/index.html)
endif()
