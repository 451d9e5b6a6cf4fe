# libFuzzer targets (clang, LFD_FUZZ=ON; the "asan" preset). Each runs for a short time in ctest from
# its seed corpus (label "fuzz"); longer by the command in the README:
#   for t in http routes command wav files; do build-asan/fuzz_$t -max_total_time=60 build-asan/tests/fuzz/found/$t tests/fuzz/corpus/$t; done
set(LFD_FUZZ_SECONDS 10 CACHE STRING "seconds each fuzzer runs in ctest")
set(LFD_FUZZ_TARGETS http routes command wav files)
add_custom_target(fuzz_targets)  # all of them (the sanitizer build's sanitizer_tests builds it)
foreach(t ${LFD_FUZZ_TARGETS})
  add_executable(fuzz_${t} fuzz_${t}.cpp)
  add_dependencies(fuzz_targets fuzz_${t})
  target_link_libraries(fuzz_${t} PRIVATE lfd_server)
  lfd_use_pch(fuzz_${t})
  target_link_options(fuzz_${t} PRIVATE -fsanitize=fuzzer)
  # libFuzzer writes what it finds into the first directory (in the build tree); the seeds stay as they are.
  file(MAKE_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/found/${t})
  add_test(NAME fuzz_${t}_smoke
           COMMAND ${CMAKE_COMMAND} -E env ASAN_OPTIONS=detect_leaks=0
                   $<TARGET_FILE:fuzz_${t}> -max_total_time=${LFD_FUZZ_SECONDS} -timeout=20 -rss_limit_mb=4096
                   ${CMAKE_CURRENT_BINARY_DIR}/found/${t} ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${t})
  set_tests_properties(fuzz_${t}_smoke PROPERTIES LABELS "fuzz" TIMEOUT 300)
endforeach()
