# libFuzzer targets (clang: -DCMAKE_CXX_COMPILER=clang++ -DENTRAP_FUZZ=ON;
# scripts/fuzz.sh builds and runs them). Each links the libraries, built
# with the same sanitizers and coverage.
foreach(t fuzz_scenario fuzz_set fuzz_robots_file fuzz_pose fuzz_epuck_reply fuzz_run_folder)
  add_executable(${t} ${t}.cpp)
  target_link_libraries(${t} PRIVATE entrap_core entrap_robots)
  target_compile_features(${t} PRIVATE cxx_std_20)
  target_link_options(${t} PRIVATE -fsanitize=fuzzer)
endforeach()
