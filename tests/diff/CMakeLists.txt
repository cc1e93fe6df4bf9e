# q3light diff's tests: one executable (every test_*.cpp here), its tests registered with ctest.
file(GLOB DIFF_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
q3_test(diff_tests SOURCES ${DIFF_TESTS} LIBS q3diff q3lightcore)
add_dependencies(diff_tests q3light)
