# Reliability (docs/reliability.md): fuzz regressions, hostile input to the q3light binary, no lost maps,
# deterministic output, numerical robustness of direct light.
add_library(q3reliability STATIC process.cpp scene_builder.cpp)
target_link_libraries(q3reliability PUBLIC q3testsupport q3bsp GTest::gtest)
target_include_directories(q3reliability PUBLIC ${CMAKE_SOURCE_DIR}/tests)
if(Q3LIGHT_SANITIZE)
  # Address-space limits cannot be used under ASan; tests look for sanitizer reports in the output.
  target_compile_definitions(q3reliability PUBLIC Q3LIGHT_SANITIZED=1)
endif()

# The harness of the fuzz targets, built here with the normal compiler, replays what they found.
q3_test(reliability_fuzz_regressions SOURCES test_fuzz_regressions.cpp ${CMAKE_SOURCE_DIR}/fuzz/harness.cpp
        LIBS q3reliability)
q3_test(reliability_parser_hardening SOURCES test_parser_hardening.cpp LIBS q3reliability PkgConfig::LIBZIP)

# Tests that run the q3light binary.
foreach(name bad_input atomic_write determinism direct_numerics)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/test_${name}.cpp)
    q3_test(reliability_${name} SOURCES test_${name}.cpp LIBS q3reliability)
    add_dependencies(reliability_${name} q3light)
  endif()
endforeach()
