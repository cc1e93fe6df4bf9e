# Each test_*.cpp here is its own GoogleTest executable.
file(GLOB BSP_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
foreach(src ${BSP_TESTS})
  get_filename_component(name ${src} NAME_WE)
  q3_test(bsp_${name} SOURCES ${src} LIBS q3bsp q3lightcore)
  add_dependencies(bsp_${name} q3light)
endforeach()
