find_package(GTest REQUIRED)
include(GoogleTest)

set(ENTRAP_TESTS_LIST
  test_geometry
  test_scene
  test_scene_spec
  test_random
  test_agent
  test_grn
  test_params
  test_scenario
  test_state
  test_simulation
  test_robustness
  test_navigation
  test_narrow
  test_network
  test_target_index
  test_diff_drive
  test_trace
  test_indicators
  test_large_pages
  test_statistics
  test_render
  test_cli
  test_user_files
  test_thread_team
  test_tune
  test_tuning
  test_sweep
  test_epuck
  test_robots)
# fake_world: fake E-puck2 robots and tracker for the bridge's loopback tests.
add_executable(fake_world fake_world.cpp)
target_include_directories(fake_world PRIVATE ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(fake_world PRIVATE entrap_core entrap_robots)
foreach(t ${ENTRAP_TESTS_LIST})
  add_executable(${t} ${t}.cpp)
  target_include_directories(${t} PRIVATE ${PROJECT_SOURCE_DIR}/src)
  target_link_libraries(${t} PRIVATE entrap_core entrap_render entrap_robots GTest::gtest_main)
  target_compile_definitions(${t} PRIVATE
    ENTRAP_BIN="$<TARGET_FILE:entrap>"
    FAKE_WORLD_BIN="$<TARGET_FILE:fake_world>"
    ENTRAP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  if(t STREQUAL "test_robots")
    # Real-time loopback runs at 10x speed: alone, so that a loaded machine
    # does not stretch a reply past its timeout.
    gtest_discover_tests(${t} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600 RUN_SERIAL TRUE)
  else()
    gtest_discover_tests(${t} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
  endif()
endforeach()
# test_render reads the PNGs back through cairo.
target_link_libraries(test_render PRIVATE PkgConfig::CAIRO)
add_dependencies(test_cli entrap)
add_dependencies(test_user_files entrap)
add_dependencies(test_tune entrap)
add_dependencies(test_sweep entrap)
add_dependencies(test_robots entrap fake_world)

# The replay page in headless Chromium (node's test runner, playwright-core
# from tests/browser, the system's /usr/bin/chromium; scripts/setup.sh installs both).
find_program(NODE node REQUIRED)
add_test(NAME browser_replay COMMAND ${NODE} --test ${PROJECT_SOURCE_DIR}/tests/browser/replay.test.mjs)
set_tests_properties(browser_replay PROPERTIES ENVIRONMENT "ENTRAP_BIN=$<TARGET_FILE:entrap>" TIMEOUT 300)


# The installed package: cmake --install into a temporary prefix, then the
# example built by a separate project with find_package(entrap) and with
# pkg-config, and run.
add_test(NAME install_package COMMAND ${PROJECT_SOURCE_DIR}/tests/install.sh ${PROJECT_BINARY_DIR})
set_tests_properties(install_package PROPERTIES TIMEOUT 600 PASS_REGULAR_EXPRESSION "install.sh: ok")

# The soak (scripts/soak.sh): not a test of the suite, a program.
add_executable(entrap_soak soak.cpp)
target_include_directories(entrap_soak PRIVATE ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(entrap_soak PRIVATE entrap_core OpenMP::OpenMP_CXX)
