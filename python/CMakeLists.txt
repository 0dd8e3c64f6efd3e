# The Python module: python/entrap (the package) with _entrap (pybind11)
# built into build/python/entrap, so that PYTHONPATH=build/python imports it.
pybind11_add_module(_entrap MODULE entrap_py.cpp)
target_include_directories(_entrap PRIVATE ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(_entrap PRIVATE entrap_core entrap_render)
set_target_properties(_entrap PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/python/entrap)
# The package's Python files next to the module, refreshed at every build.
file(GLOB ENTRAP_PY_FILES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/entrap/*.py)
add_custom_command(TARGET _entrap POST_BUILD COMMAND ${CMAKE_COMMAND} -E copy_if_different ${ENTRAP_PY_FILES}
                   ${PROJECT_BINARY_DIR}/python/entrap/ VERBATIM)
if(ENTRAP_TESTS)
  add_test(NAME python_tests COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/tests)
  set_tests_properties(python_tests PROPERTIES
    ENVIRONMENT "PYTHONPATH=${PROJECT_BINARY_DIR}/python;ENTRAP_BIN=$<TARGET_FILE:entrap>;ENTRAP_SOURCE_DIR=${PROJECT_SOURCE_DIR}"
    TIMEOUT 900)
endif()
