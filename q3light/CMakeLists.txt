# q3lightcore: the light compiler's phases (one file each). q3diff: lighting comparison (no Embree).
# q3light: the command line tool that dispatches to both. None of these link a GL library.
file(GLOB Q3LIGHT_CORE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
list(REMOVE_ITEM Q3LIGHT_CORE_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/main.cpp)
add_library(q3lightcore STATIC ${Q3LIGHT_CORE_SOURCES})
target_link_libraries(q3lightcore PUBLIC q3bsp glm::glm embree TBB::tbb spdlog::spdlog nlohmann_json::nlohmann_json
                                  CLI11::CLI11)
target_compile_definitions(q3lightcore PUBLIC Q3LIGHT_VERSION="${PROJECT_VERSION}")
# sqrt without errno: a single instruction, no library call.
target_compile_options(q3lightcore PRIVATE -fno-math-errno)
# The sanitizer build (scripts/sanitize.sh, -O1) compiles at -O0 the files that take long to compile and
# little time to run in the sanitized tests (real maps there are lit with -faster, no bounce): the command
# line and its option table (CLI11 templates), the reports, scene building, writing, and the optional
# passes. The kernels of the direct light and the grid stay at -O1: at -O0 a real map lights four times
# slower under ASan.
if(Q3LIGHT_SANITIZE)
  set_source_files_properties(options.cpp info.cpp pipeline.cpp compile.cpp external_lightmaps.cpp
                              scene.cpp write.cpp bounce.cpp radiosity_patches.cpp dirt.cpp floodlight.cpp
                              deluxe.cpp PROPERTIES COMPILE_OPTIONS -O0)
endif()

file(GLOB Q3DIFF_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/diff/*.cpp)
if(Q3DIFF_SOURCES)
  add_library(q3diff STATIC ${Q3DIFF_SOURCES})
  target_link_libraries(q3diff PUBLIC q3bsp glm::glm nlohmann_json::nlohmann_json)
  if(Q3LIGHT_SANITIZE)
    target_compile_options(q3diff PRIVATE -O0)
  endif()
endif()

add_executable(q3light main.cpp)
target_link_libraries(q3light PRIVATE q3lightcore)
if(TARGET q3diff)
  target_link_libraries(q3light PRIVATE q3diff)
  target_compile_definitions(q3light PRIVATE Q3LIGHT_HAVE_DIFF=1)
endif()
