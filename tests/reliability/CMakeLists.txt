# Reliability (docs/reliability.md): fuzz regressions, hostile input to the q3light binary, no lost maps,
# deterministic output, numerical robustness of direct light. One executable; the harness of the fuzz
# targets, built here with the normal compiler, replays what they found.
file(GLOB RELIABILITY_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
# Child processes and built test maps, shared with the light tests.
add_library(q3reliability STATIC process.cpp scene_builder.cpp)
target_link_libraries(q3reliability PUBLIC q3bsp q3testsupport)
target_include_directories(q3reliability PUBLIC ${CMAKE_SOURCE_DIR}/tests)
q3_test_optimization(q3reliability)
q3_test(reliability_tests
        SOURCES ${RELIABILITY_TESTS} ${CMAKE_SOURCE_DIR}/fuzz/harness.cpp
        LIBS q3reliability q3bsp PkgConfig::LIBZIP)
target_include_directories(reliability_tests PRIVATE ${CMAKE_SOURCE_DIR}/tests)
add_dependencies(reliability_tests q3light)
if(Q3LIGHT_SANITIZE)
  # Address-space limits cannot be used under ASan; tests look for sanitizer reports in the output.
  target_compile_definitions(q3reliability PRIVATE Q3LIGHT_SANITIZED=1)
  target_compile_definitions(reliability_tests PRIVATE Q3LIGHT_SANITIZED=1)
endif()
