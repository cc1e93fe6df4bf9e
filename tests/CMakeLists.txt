include(GoogleTest)

# Paths the tests read their data from.
set(Q3LIGHT_TEST_DEFINES
  Q3LIGHT_OPENARENA_BASE="${Q3LIGHT_OPENARENA_BASE}"
  Q3LIGHT_TESTMAPS="${Q3LIGHT_SHARED_TESTMAPS}"
  Q3LIGHT_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
  Q3LIGHT_BINARY_DIR="${CMAKE_BINARY_DIR}")

# Test code checks; the libraries it calls do the work, at the build's level. It is compiled at -O1 (half
# the compile time of -O2), and at -O0 in the sanitizer build, where -O0 is three times cheaper than -O1.
function(q3_test_optimization target)
  if(Q3LIGHT_SANITIZE)
    target_compile_options(${target} PRIVATE -O0)
  elseif(CMAKE_BUILD_TYPE MATCHES "^(RelWithDebInfo|Release)$")
    target_compile_options(${target} PRIVATE -O1)
  endif()
endfunction()

# q3_test(NAME SOURCES... LIBS lib...): one GoogleTest executable, its tests registered with ctest.
function(q3_test name)
  cmake_parse_arguments(T "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE ${T_LIBS} q3testsupport GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE ${Q3LIGHT_TEST_DEFINES})
  q3_test_optimization(${name})
  # Labelled by folder (bsp, light, diff, viewer, reliability): scripts/test.sh picks the sanitized part by it.
  get_filename_component(folder ${CMAKE_CURRENT_SOURCE_DIR} NAME)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 900 LABELS ${folder})
endfunction()

add_library(q3testsupport STATIC support/test_support.cpp)
target_link_libraries(q3testsupport PUBLIC q3bsp GTest::gtest)
target_include_directories(q3testsupport PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(q3testsupport PUBLIC ${Q3LIGHT_TEST_DEFINES})
q3_test_optimization(q3testsupport)

foreach(dir bsp light diff viewer reliability)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()
