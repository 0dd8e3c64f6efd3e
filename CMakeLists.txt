cmake_minimum_required(VERSION 3.21)
project(entrap VERSION 0.2.0 DESCRIPTION "Adaptive grouping entrapping of multiple targets by swarms" LANGUAGES CXX)

# entrap builds the same whether it is the top-level project or inside
# another one (add_subdirectory, FetchContent): every path below is the
# project's own, and the tool, tests and benchmarks are on by default only
# at the top level.
if(PROJECT_IS_TOP_LEVEL)
  set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
  if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
    set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
  endif()
endif()

option(ENTRAP_CLI "Build the entrap command-line tool" ${PROJECT_IS_TOP_LEVEL})
option(ENTRAP_TESTS "Build the tests (needs the command-line tool)" ${PROJECT_IS_TOP_LEVEL})
option(ENTRAP_BENCH "Build the benchmark program" ${PROJECT_IS_TOP_LEVEL})
option(ENTRAP_INSTALL "Generate the install rules and the CMake package" ${PROJECT_IS_TOP_LEVEL})
option(ENTRAP_PYTHON "Build the Python module (needs pybind11 and numpy)" ${PROJECT_IS_TOP_LEVEL})
option(ENTRAP_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(ENTRAP_WERROR "Treat warnings as errors" OFF)
option(ENTRAP_FUZZ "Build the libFuzzer targets in fuzz/ (clang only; scripts/fuzz.sh)" OFF)
option(ENTRAP_MPI "Spread compare, sweep and tune over MPI ranks when OpenMPI is found" ON)
if(ENTRAP_TESTS)
  set(ENTRAP_CLI ON)
endif()

include(GNUInstallDirs)
find_package(yaml-cpp REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(OpenMP REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(CAIRO REQUIRED IMPORTED_TARGET cairo)
# Debian's Python (its numpy, pytest, nbclient), not a pyenv one first on PATH.
if(ENTRAP_PYTHON)
  if(NOT DEFINED Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
    set(Python3_EXECUTABLE /usr/bin/python3)
  endif()
  find_package(Python3 COMPONENTS Interpreter Development)
  find_package(pybind11 CONFIG)
  if(NOT Python3_FOUND OR NOT pybind11_FOUND)
    message(STATUS "entrap: no Python 3 development files or pybind11; the Python module is not built")
    set(ENTRAP_PYTHON OFF)
  endif()
endif()

set(ENTRAP_GNU_LIKE "$<COMPILE_LANG_AND_ID:CXX,GNU,Clang,AppleClang>")

# Options of entrap's own targets (never a consumer's): warnings, and two
# flags that change no result (the recorded hashes of the tests hold): sqrt
# never sets errno here, and nothing reads floating-point exception flags.
function(entrap_own_target target)
  target_compile_features(${target} PRIVATE cxx_std_20)
  set_target_properties(${target} PROPERTIES CXX_EXTENSIONS OFF)
  target_compile_options(${target} PRIVATE
    $<${ENTRAP_GNU_LIKE}:-Wall -Wextra -Wpedantic -Wshadow -fno-math-errno -fno-trapping-math>
    $<$<AND:${ENTRAP_GNU_LIKE},$<BOOL:${ENTRAP_WERROR}>>:-Werror>)
endfunction()

if(ENTRAP_SANITIZE OR ENTRAP_FUZZ)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()
if(ENTRAP_FUZZ)
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()

# Built-in scenarios: every scenarios/*.yaml compiled into the library.
file(GLOB ENTRAP_SCENARIO_FILES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/scenarios/*.yaml)
list(SORT ENTRAP_SCENARIO_FILES)
set(ENTRAP_BUILTIN_ENTRIES "")
foreach(f ${ENTRAP_SCENARIO_FILES})
  file(READ ${f} text)
  get_filename_component(n ${f} NAME_WE)
  string(APPEND ENTRAP_BUILTIN_ENTRIES "      {\"${n}\", R\"ENTRAP_YAML(${text})ENTRAP_YAML\"},\n")
endforeach()
configure_file(src/io/builtin_scenarios.cpp.in ${PROJECT_BINARY_DIR}/generated/builtin_scenarios.cpp @ONLY)
configure_file(include/entrap/version.hpp.in ${PROJECT_BINARY_DIR}/generated/entrap/version.hpp @ONLY)

# A library of entrap: its own options, hidden symbols but for the public
# headers' declarations (include/entrap/export.hpp), the public headers at
# build and install time, src/ for the private ones.
function(entrap_library target export_name)
  add_library(${target} ${ARGN})
  add_library(entrap::${export_name} ALIAS ${target})
  entrap_own_target(${target})
  target_compile_features(${target} PUBLIC cxx_std_20)
  set_target_properties(${target} PROPERTIES
    EXPORT_NAME ${export_name}
    VERSION ${PROJECT_VERSION}
    SOVERSION ${PROJECT_VERSION_MAJOR}.${PROJECT_VERSION_MINOR}
    CXX_VISIBILITY_PRESET hidden
    VISIBILITY_INLINES_HIDDEN ON)
  # The Python module links the static libraries into a shared object.
  if(ENTRAP_PYTHON)
    set_target_properties(${target} PROPERTIES POSITION_INDEPENDENT_CODE ON)
  endif()
  target_include_directories(${target}
    PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include> $<BUILD_INTERFACE:${PROJECT_BINARY_DIR}/generated>
           $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>
    PRIVATE ${PROJECT_SOURCE_DIR}/src)
endfunction()

# The simulator, the controllers, the indicators, scenario files and run folders.
entrap_library(entrap_core core
  src/geometry/geometry.cpp
  src/sim/random.cpp
  src/sim/scene.cpp
  src/sim/navigation.cpp
  src/sim/scene_spec.cpp
  src/sim/state.cpp
  src/sim/simulation.cpp
  src/sim/neighbours.cpp
  src/sim/census.cpp
  src/sim/sensing.cpp
  src/sim/commands.cpp
  src/sim/moves.cpp
  src/sim/cores.cpp
  src/sim/thread_team.cpp
  src/sim/diff_drive.cpp
  src/sim/large_pages.cpp
  src/controllers/registry.cpp
  src/controllers/agent/equations.cpp
  src/controllers/agent/seq.cpp
  src/controllers/agent/network.cpp
  src/controllers/agent/batch.cpp
  src/controllers/agent/params.cpp
  src/controllers/agent/navigation.cpp
  src/controllers/grn/grn.cpp
  src/metrics/indicators.cpp
  src/metrics/statistics.cpp
  src/metrics/runner.cpp
  src/metrics/tuning.cpp
  src/io/params.cpp
  src/io/scenario.cpp
  src/io/run_folder.cpp
  ${PROJECT_BINARY_DIR}/generated/builtin_scenarios.cpp)
# Results must not depend on fused multiply-add contraction, in our code and
# in the consumer's compilation of our inline header math: a usage requirement.
target_compile_options(entrap_core PUBLIC $<${ENTRAP_GNU_LIKE}:-ffp-contract=off>)
# Public headers use nlohmann-json (run.json, metrics, resolved scenarios);
# yaml-cpp and OpenMP are implementation details.
target_link_libraries(entrap_core PUBLIC nlohmann_json::nlohmann_json PRIVATE yaml-cpp OpenMP::OpenMP_CXX)

# The robot bridge: wire formats and the real-time loop (POSIX sockets).
entrap_library(entrap_robots robots src/robots/epuck.cpp src/robots/bridge.cpp)
target_link_libraries(entrap_robots PUBLIC entrap_core PRIVATE yaml-cpp)

# Pictures of runs (reads run folders only); the simulation library knows nothing of it.
entrap_library(entrap_render render src/render/render.cpp src/render/replay.cpp)
target_link_libraries(entrap_render PUBLIC entrap_core PRIVATE PkgConfig::CAIRO)

if(ENTRAP_CLI)
  find_package(CLI11 REQUIRED)
  find_package(Pagmo REQUIRED)  # entrap tune's optimisers (Debian libpagmo-dev)
  # compare, sweep and tune across MPI ranks when OpenMPI is there (Debian libopenmpi-dev).
  if(ENTRAP_MPI)
    find_package(MPI COMPONENTS CXX)
  endif()
  add_executable(entrap app/main.cpp app/cmd_run.cpp app/cmd_validate.cpp app/cmd_list.cpp app/cmd_compare.cpp app/cmd_render.cpp
                        app/cmd_robots.cpp app/cmd_tune.cpp app/cmd_sweep.cpp app/cluster.cpp app/progress.cpp app/util.cpp
                        app/options.cpp app/python_controllers.cpp)
  entrap_own_target(entrap)
  # Controllers written in Python, run by the command through an embedded
  # interpreter (controller.name: python), when the Python module is built.
  if(ENTRAP_PYTHON)
    target_link_libraries(entrap PRIVATE pybind11::embed)
    target_compile_definitions(entrap PRIVATE ENTRAP_EMBED_PYTHON)
    target_include_directories(entrap PRIVATE ${PROJECT_SOURCE_DIR}/python)
  endif()
  target_include_directories(entrap PRIVATE ${PROJECT_SOURCE_DIR}/src)
  target_link_libraries(entrap PRIVATE entrap_core entrap_render entrap_robots CLI11::CLI11 Pagmo::pagmo)
  # pagmo's CMA-ES holds Eigen vectors allocated inside libpagmo with plain
  # malloc (glibc's is 16-byte aligned); Eigen would free them with its own
  # aligned free in code built with AddressSanitizer. Say what libpagmo assumed.
  target_compile_definitions(entrap PRIVATE EIGEN_MALLOC_ALREADY_ALIGNED=1)
  if(MPI_CXX_FOUND)
    target_link_libraries(entrap PRIVATE MPI::MPI_CXX OpenMP::OpenMP_CXX)
    target_compile_definitions(entrap PRIVATE ENTRAP_HAVE_MPI)
  else()
    message(STATUS "entrap: OpenMPI not found; mpirun runs of compare, sweep and tune are off (install libopenmpi-dev openmpi-bin)")
  endif()
endif()

if(ENTRAP_INSTALL)
  include(CMakePackageConfigHelpers)
  install(TARGETS entrap_core entrap_render entrap_robots EXPORT entrapTargets
          ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
          LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
          RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
  if(ENTRAP_CLI)
    install(TARGETS entrap RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
  endif()
  install(DIRECTORY include/entrap DESTINATION ${CMAKE_INSTALL_INCLUDEDIR} FILES_MATCHING PATTERN "*.hpp")
  install(FILES ${PROJECT_BINARY_DIR}/generated/entrap/version.hpp DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/entrap)
  set(ENTRAP_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/entrap)
  install(EXPORT entrapTargets NAMESPACE entrap:: DESTINATION ${ENTRAP_CMAKE_DIR})
  # A static library's private dependencies are the consumer's to link.
  if(BUILD_SHARED_LIBS)
    set(ENTRAP_STATIC OFF)
    set(ENTRAP_PC_LIBS_PRIVATE "")
  else()
    set(ENTRAP_STATIC ON)
    set(ENTRAP_PC_LIBS_PRIVATE "${OpenMP_CXX_FLAGS}")
  endif()
  configure_package_config_file(cmake/entrapConfig.cmake.in ${PROJECT_BINARY_DIR}/entrapConfig.cmake INSTALL_DESTINATION ${ENTRAP_CMAKE_DIR})
  # 0.x: a new minor version may change the interface (docs/reference/design.md, "Versions").
  write_basic_package_version_file(${PROJECT_BINARY_DIR}/entrapConfigVersion.cmake COMPATIBILITY SameMinorVersion)
  install(FILES ${PROJECT_BINARY_DIR}/entrapConfig.cmake ${PROJECT_BINARY_DIR}/entrapConfigVersion.cmake DESTINATION ${ENTRAP_CMAKE_DIR})
  configure_file(cmake/entrap.pc.in ${PROJECT_BINARY_DIR}/entrap.pc @ONLY)
  install(FILES ${PROJECT_BINARY_DIR}/entrap.pc DESTINATION ${CMAKE_INSTALL_LIBDIR}/pkgconfig)
endif()

if(ENTRAP_TESTS)
  enable_testing()
  add_subdirectory(tests)
  add_subdirectory(examples)
endif()
if(ENTRAP_PYTHON)
  add_subdirectory(python)
endif()
if(ENTRAP_BENCH)
  find_package(benchmark QUIET)
  if(benchmark_FOUND)
    add_subdirectory(bench)
  endif()
endif()
if(ENTRAP_FUZZ)
  add_subdirectory(fuzz)
endif()
