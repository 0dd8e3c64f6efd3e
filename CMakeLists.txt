cmake_minimum_required(VERSION 3.20)
project(entrap VERSION 0.1.0 DESCRIPTION "Adaptive grouping entrapping of multiple targets by swarms" LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(ENTRAP_TESTS "Build the tests" ON)
option(ENTRAP_BENCH "Build the benchmark program" ON)
option(ENTRAP_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(ENTRAP_WERROR "Treat warnings as errors" OFF)

find_package(yaml-cpp REQUIRED)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(OpenMP REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(CAIRO REQUIRED IMPORTED_TARGET cairo)

# Results must not depend on fused multiply-add contraction. sqrt never sets
# errno here (no negative arguments), so it can be a single instruction; and
# nothing reads floating-point exception flags, so the compiler may compute
# both sides of a select (-fno-trapping-math). Neither changes a result (the
# recorded hashes of the tests hold).
add_compile_options(-Wall -Wextra -Wpedantic -Wshadow -ffp-contract=off -fno-math-errno -fno-trapping-math)
if(ENTRAP_WERROR)
  add_compile_options(-Werror)
endif()
if(ENTRAP_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

# Built-in scenarios: every scenarios/*.yaml compiled into the program.
file(GLOB ENTRAP_SCENARIO_FILES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/scenarios/*.yaml)
list(SORT ENTRAP_SCENARIO_FILES)
set(ENTRAP_BUILTIN_ENTRIES "")
foreach(f ${ENTRAP_SCENARIO_FILES})
  file(READ ${f} text)
  get_filename_component(n ${f} NAME_WE)
  string(APPEND ENTRAP_BUILTIN_ENTRIES "      {\"${n}\", R\"ENTRAP_YAML(${text})ENTRAP_YAML\"},\n")
endforeach()
configure_file(src/io/builtin_scenarios.cpp.in ${CMAKE_BINARY_DIR}/generated/builtin_scenarios.cpp @ONLY)
configure_file(include/entrap/version.hpp.in ${CMAKE_BINARY_DIR}/generated/entrap/version.hpp @ONLY)

add_library(entrap_core STATIC
  src/geometry/geometry.cpp
  src/sim/random.cpp
  src/sim/scene.cpp
  src/sim/state.cpp
  src/sim/simulation.cpp
  src/sim/diff_drive.cpp
  src/controllers/registry.cpp
  src/controllers/agent/agent.cpp
  src/controllers/grn/grn.cpp
  src/metrics/indicators.cpp
  src/metrics/statistics.cpp
  src/io/params.cpp
  src/io/scenario.cpp
  src/io/trace.cpp
  ${CMAKE_BINARY_DIR}/generated/builtin_scenarios.cpp)
target_include_directories(entrap_core PUBLIC include ${CMAKE_BINARY_DIR}/generated)
target_link_libraries(entrap_core PUBLIC yaml-cpp nlohmann_json::nlohmann_json OpenMP::OpenMP_CXX)

# The robot bridge: wire formats and the real-time loop (POSIX sockets).
add_library(entrap_robots STATIC src/robots/epuck.cpp src/robots/bridge.cpp)
target_link_libraries(entrap_robots PUBLIC entrap_core)

# Pictures of runs (reads run folders only); the simulation library knows nothing of it.
add_library(entrap_render STATIC src/render/render.cpp src/render/replay.cpp)
target_link_libraries(entrap_render PUBLIC entrap_core PkgConfig::CAIRO)

add_executable(entrap app/main.cpp app/cmd_run.cpp app/cmd_validate.cpp app/cmd_list.cpp app/cmd_compare.cpp app/cmd_render.cpp app/cmd_robots.cpp app/progress.cpp)
target_link_libraries(entrap PRIVATE entrap_core entrap_render entrap_robots CLI11::CLI11)

if(ENTRAP_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(ENTRAP_BENCH)
  find_package(benchmark QUIET)
  if(benchmark_FOUND)
    add_subdirectory(bench)
  endif()
endif()
