# q3view tests. All rendering is headless (OSMesa, software GL): small images only.
if(NOT TARGET q3viewcore)
  return()
endif()

q3_test(viewer_math SOURCES test_viewer_math.cpp LIBS q3viewcore)
q3_test(viewer_render SOURCES test_viewer_render.cpp LIBS q3viewcore)
q3_test(viewer_map SOURCES test_viewer_map.cpp LIBS q3viewcore)
q3_test(viewer_engine SOURCES test_viewer_engine.cpp LIBS q3viewcore)

# Runs scripts/gallery.sh with the built q3view and checks the images it writes.
q3_test(viewer_gallery SOURCES test_viewer_gallery.cpp LIBS q3viewcore)
add_dependencies(viewer_gallery q3view)
target_compile_definitions(viewer_gallery PRIVATE Q3VIEW_EXECUTABLE="$<TARGET_FILE:q3view>")

# Drives the built q3view headless with --watch and --relight (which runs the built q3light).
q3_test(viewer_live SOURCES test_viewer_live.cpp LIBS q3viewcore)
add_dependencies(viewer_live q3view q3light)
target_compile_definitions(viewer_live PRIVATE Q3VIEW_EXECUTABLE="$<TARGET_FILE:q3view>")
