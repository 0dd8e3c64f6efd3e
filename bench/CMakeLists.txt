add_executable(entrap_bench bench.cpp scenes.cpp)
target_link_libraries(entrap_bench PRIVATE entrap_core benchmark::benchmark)
add_executable(entrap_step_time step_time.cpp scenes.cpp)
target_link_libraries(entrap_step_time PRIVATE entrap_core)
