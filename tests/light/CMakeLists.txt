# Each test_*.cpp here is its own GoogleTest executable.
file(GLOB LIGHT_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
foreach(src ${LIGHT_TESTS})
  get_filename_component(name ${src} NAME_WE)
  q3_test(light_${name} SOURCES ${src} LIBS q3lightcore)
  add_dependencies(light_${name} q3light)
endforeach()
# The vertex-light scenes are built with the reliability tests' SceneBuilder.
target_link_libraries(light_test_vertex_light PRIVATE q3reliability)
