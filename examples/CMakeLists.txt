# The examples, built in the source tree against the libraries (run as a
# test), and tests/install.sh builds them again against the installed package.
add_executable(example_embed embed/main.cpp)
target_link_libraries(example_embed PRIVATE entrap::core)
add_test(NAME example_embed COMMAND example_embed)
set_tests_properties(example_embed PROPERTIES PASS_REGULAR_EXPRESSION "entrap [0-9.]+: ok")
