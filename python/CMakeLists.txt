# The Python module: python/entrap (the package) with _entrap (pybind11)
# built into build/python/entrap, so that PYTHONPATH=build/python imports it.
pybind11_add_module(_entrap MODULE entrap_py.cpp)
target_include_directories(_entrap PRIVATE ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(_entrap PRIVATE entrap_core entrap_render)
set_target_properties(_entrap PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/python/entrap)
# The package's Python files next to the module, refreshed at every build.
file(GLOB ENTRAP_PY_FILES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/entrap/*.py)
# (A target of its own, so that an edited .py file is copied without a relink.)
add_custom_target(entrap_py_files ALL COMMAND ${CMAKE_COMMAND} -E make_directory ${PROJECT_BINARY_DIR}/python/entrap
                  COMMAND ${CMAKE_COMMAND} -E copy_if_different ${ENTRAP_PY_FILES} ${PROJECT_BINARY_DIR}/python/entrap/ VERBATIM)
add_dependencies(_entrap entrap_py_files)
if(ENTRAP_TESTS)
  add_test(NAME python_tests COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/tests)
  set_tests_properties(python_tests PROPERTIES
    ENVIRONMENT "PYTHONPATH=${PROJECT_BINARY_DIR}/python;ENTRAP_BIN=$<TARGET_FILE:entrap>;ENTRAP_SOURCE_DIR=${PROJECT_SOURCE_DIR}"
    TIMEOUT 900)
endif()
# Installed with the rest (cmake --install), into ENTRAP_PYTHON_INSTALL_DIR
# under the prefix: by default the prefix's site-packages for this Python
# (with --prefix ~/.local that is the user's site, which python3 reads
# without PYTHONPATH). pip builds through setup.py (scikit-build), which sets
# the folder to its package's and installs the .py files itself.
set(ENTRAP_PYTHON_INSTALL_DIR "lib/python${Python3_VERSION_MAJOR}.${Python3_VERSION_MINOR}/site-packages/entrap"
    CACHE STRING "Where cmake --install puts the Python package, relative to the prefix")
install(TARGETS _entrap LIBRARY DESTINATION ${ENTRAP_PYTHON_INSTALL_DIR} COMPONENT python)
if(NOT SKBUILD)
  install(FILES ${ENTRAP_PY_FILES} DESTINATION ${ENTRAP_PYTHON_INSTALL_DIR} COMPONENT python)
endif()
# pip's package carries the command too (entrap.sweep and entrap.tune run it).
if(SKBUILD AND TARGET entrap)
  install(TARGETS entrap RUNTIME DESTINATION ${ENTRAP_PYTHON_INSTALL_DIR}/bin COMPONENT python)
endif()
