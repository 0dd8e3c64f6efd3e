# A program of its own that uses the installed entrap package.
cmake_minimum_required(VERSION 3.21)
project(entrap_embed LANGUAGES CXX)
find_package(entrap 0.2 REQUIRED)
add_executable(embed main.cpp)
target_link_libraries(embed PRIVATE entrap::core)
