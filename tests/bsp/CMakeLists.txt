# The format library's tests: one executable (every test_*.cpp here), its tests registered with ctest.
file(GLOB BSP_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
q3_test(bsp_tests SOURCES ${BSP_TESTS} LIBS q3bsp q3lightcore)
add_dependencies(bsp_tests q3light)
