find_package(GTest REQUIRED)
find_package(benchmark REQUIRED)
find_package(Boost 1.74 REQUIRED)

# The tests' precompiled headers (LFD_PCH): the libraries' and GoogleTest, built once, used by every test.
if(LFD_PCH)
  file(CONFIGURE OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/pch.cpp CONTENT "")
  add_library(lfd_test_pch OBJECT ${CMAKE_CURRENT_BINARY_DIR}/pch.cpp)
  target_link_libraries(lfd_test_pch PRIVATE lfd_core GTest::gtest)
  target_precompile_headers(lfd_test_pch PRIVATE ${LFD_PCH_HEADERS} <random> <gtest/gtest.h>)
endif()
function(lfd_use_test_pch target)
  if(LFD_PCH)
    target_precompile_headers(${target} REUSE_FROM lfd_test_pch)
  endif()
endfunction()

set(LFD_UNIT_TESTS robot_model task_space dtw promp precision correction controller demonstration skill learn timing conditioning config command objects session cli json)
foreach(t ${LFD_UNIT_TESTS})
  add_executable(test_${t} unit/test_${t}.cpp)
  target_include_directories(test_${t} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(test_${t} PRIVATE lfd_core GTest::gtest GTest::gtest_main)
  lfd_use_test_pch(test_${t})
  gtest_discover_tests(test_${t} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS "core")
endforeach()

# The server's own tests (also run under the sanitizers).
add_executable(test_server server/test_server.cpp server/test_speakers.cpp server/test_package_files.cpp)
target_include_directories(test_server PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(test_server PRIVATE lfd_server GTest::gtest GTest::gtest_main)
lfd_use_test_pch(test_server)
gtest_discover_tests(test_server DISCOVERY_TIMEOUT 60 PROPERTIES LABELS "server")

add_executable(test_attacks server/test_attacks.cpp)
target_include_directories(test_attacks PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(test_attacks PRIVATE lfd_server GTest::gtest GTest::gtest_main)
target_compile_definitions(test_attacks PRIVATE LFD_SOURCE_DIR="${LFD_SOURCE_DIR}")
lfd_use_test_pch(test_attacks)
gtest_discover_tests(test_attacks DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300 LABELS "server")

if(LFD_FUZZ)
  add_subdirectory(fuzz)
endif()
# Speech (the rest of its tests below): the second pass begun early runs on a thread beside the live
# decoders, so its tests run in the sanitizer build too (label server).
add_executable(test_speech speech/test_speech.cpp)
target_include_directories(test_speech PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(test_speech PRIVATE lfd_server GTest::gtest GTest::gtest_main)
lfd_use_test_pch(test_speech)
target_compile_definitions(test_speech PRIVATE LFD_SOURCE_DIR="${LFD_SOURCE_DIR}")
gtest_discover_tests(test_speech TEST_FILTER "Speech.*SecondPass*" DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600 LABELS "server")
if(LFD_SANITIZE)
  # What the sanitizer build's tests need, as one target (cmake --build --preset asan): make builds the
  # goals of one command line one after another, each with -j2 inside it only, which left a core idle
  # for a third of the build (12 min); one goal lets make run any two of their files at once.
  add_custom_target(sanitizer_tests)
  foreach(t ${LFD_UNIT_TESTS})
    add_dependencies(sanitizer_tests test_${t})
  endforeach()
  add_dependencies(sanitizer_tests test_server test_attacks test_speech)
  if(LFD_FUZZ)
    add_dependencies(sanitizer_tests fuzz_targets)
  endif()
  return()  # the sanitizer build runs the core, server and fuzz tests only (and the speech tests above)
endif()

add_executable(lfd-bench bench/bench_core.cpp)
target_link_libraries(lfd-bench PRIVATE lfd_sim lfd_server benchmark::benchmark)
# The peer: MuJoCo (Debian's libmujoco-dev, from setup.sh) stepping the same URDF, reported beside BM_WorldStep.
# Its CMake package names include directories Debian 12 does not install (libqhull_r): the header and the
# library are found directly.
find_path(MUJOCO_INCLUDE_DIR mujoco/mujoco.h)
find_library(MUJOCO_LIBRARY mujoco)
if(MUJOCO_INCLUDE_DIR AND MUJOCO_LIBRARY)
  target_include_directories(lfd-bench PRIVATE ${MUJOCO_INCLUDE_DIR})
  target_link_libraries(lfd-bench PRIVATE ${MUJOCO_LIBRARY})
  target_compile_definitions(lfd-bench PRIVATE LFD_HAVE_MUJOCO=1)
endif()
# The benchmarks must at least run once in the suite (their figures are read from --benchmark_format=json).
add_test(NAME bench_smoke COMMAND lfd-bench --benchmark_min_time=0.01)
add_test(NAME cli_synthetic COMMAND lfd-synthetic --demos 3)

foreach(t world teacher experiment camera backend session_sim study)
  add_executable(test_sim_${t} sim/test_${t}.cpp)
  target_include_directories(test_sim_${t} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(test_sim_${t} PRIVATE lfd_sim GTest::gtest GTest::gtest_main)
  lfd_use_test_pch(test_sim_${t})
  gtest_discover_tests(test_sim_${t} DISCOVERY_TIMEOUT 60)
endforeach()
add_test(NAME cli_experiment_small COMMAND lfd-experiment --condition spoken --demos 1 --test-cells "2,2" --trials 1)
# lfd-study on a real single-node Slurm started by the test (munged, slurmctld, slurmd), against --local
# killed half-way and resumed: the merged results equal byte for byte.
add_test(NAME study_slurm COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/study/test_study_slurm.sh $<TARGET_FILE:lfd-study>)
set_tests_properties(study_slurm PROPERTIES TIMEOUT 300 PROCESSORS 2)

find_program(NODE node REQUIRED)
add_test(NAME e2e_dashboard COMMAND ${NODE} ${CMAKE_CURRENT_SOURCE_DIR}/e2e/dashboard.mjs $<TARGET_FILE:lfd-server>
         ${LFD_SOURCE_DIR}/web/dist ${CMAKE_BINARY_DIR}/e2e-dashboard.png)
set_tests_properties(e2e_dashboard PROPERTIES TIMEOUT 480 COST 20000)
# A whole teaching session from the keyboard alone (no mouse or pointer event).
add_test(NAME e2e_keyboard COMMAND ${NODE} ${CMAKE_CURRENT_SOURCE_DIR}/e2e/keyboard.mjs $<TARGET_FILE:lfd-server>
         ${LFD_SOURCE_DIR}/web/dist ${CMAKE_BINARY_DIR}/e2e-keyboard.png)
set_tests_properties(e2e_keyboard PROPERTIES TIMEOUT 240)
# An object named at run time, taught and drawn under from the page (issue 14, item 4).
add_test(NAME e2e_named_object COMMAND ${NODE} ${CMAKE_CURRENT_SOURCE_DIR}/e2e/named_object.mjs $<TARGET_FILE:lfd-server>
         ${LFD_SOURCE_DIR}/web/dist ${CMAKE_BINARY_DIR}/e2e-named-object.png ${LFD_SOURCE_DIR}/core/config/lfd-plus.json)
set_tests_properties(e2e_named_object PROPERTIES TIMEOUT 300)
# The URDF's package:// meshes in the 3D view (a package on ROS_PACKAGE_PATH, a texture, a missing one).
add_test(NAME e2e_meshes COMMAND ${NODE} ${CMAKE_CURRENT_SOURCE_DIR}/e2e/meshes.mjs $<TARGET_FILE:lfd-server>
         ${LFD_SOURCE_DIR}/web/dist ${CMAKE_BINARY_DIR}/e2e-meshes.png)
set_tests_properties(e2e_meshes PROPERTIES TIMEOUT 120)
# The REST API against its description (GET /api/v1/openapi.json): every route's real answers, bodies and refusals.
add_test(NAME e2e_openapi COMMAND ${NODE} ${CMAKE_CURRENT_SOURCE_DIR}/e2e/openapi.mjs $<TARGET_FILE:lfd-server> $<TARGET_FILE:make-speech-wav>)
set_tests_properties(e2e_openapi PROPERTIES TIMEOUT 180)

add_executable(test_server_crash server/test_crash.cpp)
target_include_directories(test_server_crash PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(test_server_crash PRIVATE lfd_core Boost::headers GTest::gtest GTest::gtest_main)
lfd_use_test_pch(test_server_crash)
target_compile_definitions(test_server_crash PRIVATE LFD_SERVER_BINARY="$<TARGET_FILE:lfd-server>")
add_dependencies(test_server_crash lfd-server)
gtest_discover_tests(test_server_crash DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)

# The server's figures (stream delay to 10 clients, GET /state latency under load): JSON on stdout.
add_executable(lfd-bench-server bench/bench_server.cpp)
target_include_directories(lfd-bench-server PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(lfd-bench-server PRIVATE lfd_server)
add_test(NAME bench_server_smoke COMMAND lfd-bench-server --quick)

# The server under load and abuse (issue 12): connections, slow clients, streams, dictations while a
# reproduction runs; tick lateness, legitimate latency, threads and RSS before/after. JSON on stdout.
add_executable(lfd-bench-soak bench/bench_soak.cpp)
target_include_directories(lfd-bench-soak PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(lfd-bench-soak PRIVATE lfd_server)
add_test(NAME bench_soak_smoke COMMAND lfd-bench-soak --quick)
set_tests_properties(bench_soak_smoke PROPERTIES TIMEOUT 180 LABELS "server")

# Speech: a corpus synthesized at test time with espeak-ng (nothing recorded is committed); test_speech is
# defined above (its early-second-pass tests run in the sanitizer build too).
# The whole grammar (546 utterances decoded in order: ~250 s of one core, twice that on a busy CI host) is
# the longest test, the enrolment's the next: their COSTs make ctest start them first (a clean clone has
# no cost data), so the others run beside them instead of after them (so do e2e_dashboard's and ros_stack's).
gtest_discover_tests(test_speech TEST_FILTER "Speech.EveryGrammarSentence*" DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 1200 COST 100000)
gtest_discover_tests(test_speech TEST_FILTER "Speech.EnrolmentAdaptsTheModelToTheVoice" DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600 COST 50000)
gtest_discover_tests(test_speech TEST_FILTER "-Speech.EveryGrammarSentence*:Speech.EnrolmentAdaptsTheModelToTheVoice:Speech.*SecondPass*" DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
add_executable(lfd-tune-speech speech/tune_speech.cpp)
target_include_directories(lfd-tune-speech PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(lfd-tune-speech PRIVATE lfd_server)
add_executable(make-speech-wav speech/make_wav.cpp)
target_include_directories(make-speech-wav PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(make-speech-wav PRIVATE lfd_server)
add_test(NAME e2e_speech COMMAND ${NODE} ${CMAKE_CURRENT_SOURCE_DIR}/e2e/speech.mjs $<TARGET_FILE:lfd-server>
         ${LFD_SOURCE_DIR}/web/dist $<TARGET_FILE:make-speech-wav> ${CMAKE_BINARY_DIR}/e2e-speech.png)
set_tests_properties(e2e_speech PROPERTIES TIMEOUT 120)
# A real person's word (no command) from the fake microphone halts a reproduction on the voice.
add_test(NAME e2e_voice_halt COMMAND ${NODE} ${CMAKE_CURRENT_SOURCE_DIR}/e2e/voice_halt.mjs $<TARGET_FILE:lfd-server>
         ${LFD_SOURCE_DIR}/web/dist $<TARGET_FILE:make-speech-wav> ${CMAKE_CURRENT_SOURCE_DIR}/data/speech-commands-dev/_unknown_/bed_28497c5b_nohash_0.wav
         ${CMAKE_BINARY_DIR}/e2e-voice-halt.png)
set_tests_properties(e2e_voice_halt PROPERTIES TIMEOUT 120)
# The web toolchain on Debian 12's Node 18: the dashboard built and a browser test run with it.
add_test(NAME web_node18 COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/e2e/node18.sh $<TARGET_FILE:lfd-server> $<TARGET_FILE:make-speech-wav>)
set_tests_properties(web_node18 PROPERTIES TIMEOUT 180)
add_test(NAME e2e_enrolment COMMAND ${NODE} ${CMAKE_CURRENT_SOURCE_DIR}/e2e/enrolment.mjs $<TARGET_FILE:lfd-server>
         ${LFD_SOURCE_DIR}/web/dist $<TARGET_FILE:make-speech-wav> ${CMAKE_BINARY_DIR}/e2e-enrolment.png)
set_tests_properties(e2e_enrolment PROPERTIES TIMEOUT 240)

# Speech figures (recognition real-time factor, end of utterance -> reply, "stop" onset -> halt): JSON.
add_executable(lfd-bench-speech bench/bench_speech.cpp)
target_include_directories(lfd-bench-speech PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(lfd-bench-speech PRIVATE lfd_server)
add_test(NAME bench_speech_smoke COMMAND lfd-bench-speech --quick)
# The real recordings in tests/data/speech-commands-dev (their README and LICENSE beside them).
foreach(t lfd-tune-speech lfd-bench-speech make-speech-wav)
  target_compile_definitions(${t} PRIVATE LFD_SOURCE_DIR="${LFD_SOURCE_DIR}")
endforeach()
lfd_use_pch(lfd-bench lfd-bench-server lfd-bench-soak lfd-tune-speech make-speech-wav lfd-bench-speech)

if(LFD_ROS)
# ROS: a real roscore on a free loopback port, lfd-sim-ros and lfd-server --backend ros as child
# processes (one stack for the suite: one ctest test). C++17: ROS1's message headers need it.
add_executable(test_ros ros/test_ros.cpp)
target_include_directories(test_ros PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(test_ros PRIVATE lfd_ros lfd_ros_messages Boost::headers nlohmann_json::nlohmann_json GTest::gtest GTest::gtest_main)
set_target_properties(test_ros PROPERTIES CXX_STANDARD 17)
target_compile_definitions(test_ros PRIVATE LFD_SERVER_BINARY="$<TARGET_FILE:lfd-server>" LFD_SIM_ROS_BINARY="$<TARGET_FILE:lfd-sim-ros>")
add_dependencies(test_ros lfd-server lfd-sim-ros)
add_test(NAME ros_stack COMMAND test_ros)
set_tests_properties(ros_stack PROPERTIES TIMEOUT 300 COST 10000)

# The ros backend's figures (command -> first trajectory point, arm command jitter): JSON on stdout.
add_executable(lfd-bench-ros bench/bench_ros.cpp)
target_include_directories(lfd-bench-ros PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(lfd-bench-ros PRIVATE lfd_core lfd_ros_messages Boost::headers nlohmann_json::nlohmann_json)
set_target_properties(lfd-bench-ros PROPERTIES CXX_STANDARD 17)
target_compile_definitions(lfd-bench-ros PRIVATE LFD_SERVER_BINARY="$<TARGET_FILE:lfd-server>" LFD_SIM_ROS_BINARY="$<TARGET_FILE:lfd-sim-ros>")
add_dependencies(lfd-bench-ros lfd-server lfd-sim-ros)
add_test(NAME bench_ros_smoke COMMAND lfd-bench-ros --quick)
set_tests_properties(bench_ros_smoke PROPERTIES TIMEOUT 180)
endif()
