# The light compiler's tests: one executable (every test_*.cpp here), its tests registered with ctest.
file(GLOB LIGHT_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
q3_test(light_tests SOURCES ${LIGHT_TESTS} LIBS q3lightcore)
add_dependencies(light_tests q3light)
