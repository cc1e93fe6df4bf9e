# q3view: the OpenGL viewer. All GL lives here; q3bsp and the light compiler never link it.
#
# q3viewcore: scene building (BSP, patches, synthetic meshes), camera, lighting maths, the GLSL renderer
# (GL reached only through the GlApi function table) and the OSMesa off-screen context.
# q3view: the command-line tool; it adds the GLFW window.
find_package(PkgConfig REQUIRED)
pkg_check_modules(OSMESA REQUIRED IMPORTED_TARGET osmesa)
find_package(glfw3 3.3 REQUIRED)

# The GLSL sources are embedded at build time (see docs/viewer.md); --shader-dir loads them from disk.
set(Q3VIEW_SHADER_FILES
  ${CMAKE_SOURCE_DIR}/shaders/lighting.glsl
  ${CMAKE_SOURCE_DIR}/shaders/vertex_data.glsl
  ${CMAKE_SOURCE_DIR}/shaders/scene.vert.glsl
  ${CMAKE_SOURCE_DIR}/shaders/scene.geom.glsl
  ${CMAKE_SOURCE_DIR}/shaders/scene.frag.glsl
  ${CMAKE_SOURCE_DIR}/shaders/stage.frag.glsl
  ${CMAKE_SOURCE_DIR}/shaders/screen.vert.glsl
  ${CMAKE_SOURCE_DIR}/shaders/ramp.frag.glsl)
set(Q3VIEW_EMBEDDED_SHADERS ${CMAKE_CURRENT_BINARY_DIR}/embedded_shaders.cpp)
add_custom_command(
  OUTPUT ${Q3VIEW_EMBEDDED_SHADERS}
  COMMAND ${CMAKE_COMMAND} -DOUTPUT=${Q3VIEW_EMBEDDED_SHADERS} "-DINPUTS=${Q3VIEW_SHADER_FILES}"
          -P ${CMAKE_CURRENT_SOURCE_DIR}/cmake/embed_shaders.cmake
  DEPENDS ${Q3VIEW_SHADER_FILES} ${CMAKE_CURRENT_SOURCE_DIR}/cmake/embed_shaders.cmake
  COMMENT "Embedding q3view GLSL shaders"
  VERBATIM)

add_library(q3viewcore STATIC
  bezier_patch.cpp
  bsp_scene.cpp
  camera.cpp
  camera_map.cpp
  command_line.cpp
  gl_api.cpp
  headless.cpp
  osmesa_context.cpp
  lighting.cpp
  lighting_diff.cpp
  live_preview.cpp
  engine_shader.cpp
  mesh.cpp
  renderer.cpp
  renderer_engine.cpp
  scene_file.cpp
  shader_sources.cpp
  sky.cpp
  ${Q3VIEW_EMBEDDED_SHADERS})
target_include_directories(q3viewcore PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(q3viewcore
  PUBLIC q3bsp glm::glm spdlog::spdlog
  PRIVATE PkgConfig::OSMESA OpenImageIO::OpenImageIO nlohmann_json::nlohmann_json CLI11::CLI11)
target_compile_definitions(q3viewcore PUBLIC Q3VIEW_SHADER_SOURCE_DIR="${CMAKE_SOURCE_DIR}/shaders")

add_executable(q3view main.cpp window_app.cpp)
target_link_libraries(q3view PRIVATE q3viewcore glfw)

# For scripts/engine-compare.sh: a copy of a map whose intermission camera is a given view.
add_executable(q3view-camera-map camera_map_main.cpp)
target_link_libraries(q3view-camera-map PRIVATE q3viewcore)
