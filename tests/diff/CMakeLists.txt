# Each test_*.cpp here is its own GoogleTest executable.
file(GLOB DIFF_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
foreach(src ${DIFF_TESTS})
  get_filename_component(name ${src} NAME_WE)
  q3_test(diff_${name} SOURCES ${src} LIBS q3diff q3lightcore)
  add_dependencies(diff_${name} q3light)
endforeach()
