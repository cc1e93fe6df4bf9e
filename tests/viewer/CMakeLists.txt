# q3view tests: one executable. All rendering is headless (OSMesa, software GL): small images only.
if(NOT TARGET q3viewcore)
  return()
endif()

file(GLOB VIEWER_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
q3_test(viewer_tests SOURCES ${VIEWER_TESTS} LIBS q3viewcore)
# The gallery test runs scripts/gallery.sh with the built q3view; the live-preview test drives q3view
# headless with --watch and --relight (which runs the built q3light).
add_dependencies(viewer_tests q3view q3light)
target_compile_definitions(viewer_tests PRIVATE Q3VIEW_EXECUTABLE="$<TARGET_FILE:q3view>")
