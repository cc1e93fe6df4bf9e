# The light compiler's tests: one executable (every test_*.cpp here), its tests registered with ctest.
file(GLOB LIGHT_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
# The vertex-light scenes are built with the reliability tests' SceneBuilder.
q3_test(light_tests SOURCES ${LIGHT_TESTS} LIBS q3lightcore q3reliability)
add_dependencies(light_tests q3light)
