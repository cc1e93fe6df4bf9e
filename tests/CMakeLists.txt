include(GoogleTest)

# Paths the tests read their data from.
set(Q3LIGHT_TEST_DEFINES
  Q3LIGHT_OPENARENA_BASE="${Q3LIGHT_OPENARENA_BASE}"
  Q3LIGHT_TESTMAPS="${Q3LIGHT_SHARED_TESTMAPS}"
  Q3LIGHT_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
  Q3LIGHT_BINARY_DIR="${CMAKE_BINARY_DIR}")

# q3_test(NAME SOURCES... LIBS lib...): one GoogleTest executable, its tests registered with ctest.
function(q3_test name)
  cmake_parse_arguments(T "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE ${T_LIBS} q3testsupport GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE ${Q3LIGHT_TEST_DEFINES})
  # Labelled by folder (bsp, light, diff, viewer, reliability): scripts/test.sh picks the sanitized part by it.
  get_filename_component(folder ${CMAKE_CURRENT_SOURCE_DIR} NAME)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 900 LABELS ${folder})
endfunction()

add_library(q3testsupport STATIC support/test_support.cpp)
target_link_libraries(q3testsupport PUBLIC q3bsp GTest::gtest)
target_include_directories(q3testsupport PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(q3testsupport PUBLIC ${Q3LIGHT_TEST_DEFINES})

foreach(dir bsp light diff viewer reliability)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()
