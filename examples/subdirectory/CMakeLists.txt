# entrap inside another project (add_subdirectory; FetchContent works the
# same way): only the libraries are built, under the consumer's build tree.
cmake_minimum_required(VERSION 3.21)
project(entrap_as_subdirectory LANGUAGES CXX)
set(ENTRAP_SOURCE "${CMAKE_CURRENT_LIST_DIR}/../.." CACHE PATH "entrap's source tree")
add_subdirectory(${ENTRAP_SOURCE} entrap)
foreach(t entrap test_geometry entrap_bench)
  if(TARGET ${t})
    message(FATAL_ERROR "entrap as a subproject built its ${t} target; only the libraries are a consumer's")
  endif()
endforeach()
add_executable(embed ${ENTRAP_SOURCE}/examples/embed/main.cpp)
target_link_libraries(embed PRIVATE entrap::core)
