add_executable(entrap_bench bench.cpp scenes.cpp)
target_link_libraries(entrap_bench PRIVATE entrap_core benchmark::benchmark)
