cmake_minimum_required(VERSION 3.20)
project(q3light VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "" FORCE)
endif()

option(Q3LIGHT_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(Q3LIGHT_VIEWER "Build q3view (needs OpenGL, GLFW, OSMesa)" ON)
option(Q3LIGHT_FUZZ "Build libFuzzer targets (needs clang)" OFF)

add_compile_options(-Wall -Wextra)
# Line tables only (-g1): enough for backtraces and profilers, and a quarter less compile time than -g.
if(CMAKE_BUILD_TYPE STREQUAL "RelWithDebInfo")
  add_compile_options(-g1)
endif()
if(Q3LIGHT_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  # GCC 12's flow analysis under the sanitizers reports std::function inside <regex> as maybe
  # uninitialized (a known false positive in the standard library's headers, not in ours).
  add_compile_options(-Wno-maybe-uninitialized)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(glm REQUIRED)
find_package(OpenImageIO REQUIRED)
# Debian 12's OpenImageIO target names /usr/include/opencv4, which exists only with libopencv-dev: drop
# include folders that do not exist rather than pull in OpenCV.
foreach(_target OpenImageIO::OpenImageIO OpenImageIO::OpenImageIO_Util)
  if(TARGET ${_target})
    get_target_property(_dirs ${_target} INTERFACE_INCLUDE_DIRECTORIES)
    if(_dirs)
      set(_kept "")
      foreach(_dir ${_dirs})
        if(EXISTS "${_dir}" OR _dir MATCHES "^\\$<")
          list(APPEND _kept "${_dir}")
        endif()
      endforeach()
      set_target_properties(${_target} PROPERTIES INTERFACE_INCLUDE_DIRECTORIES "${_kept}")
    endif()
  endif()
endforeach()
find_package(TBB REQUIRED)
find_package(embree 3 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(spdlog REQUIRED)
# libzip: through pkg-config (Debian 12's CMake package wants the zipcmp tools installed too).
find_package(PkgConfig REQUIRED)
pkg_check_modules(LIBZIP REQUIRED IMPORTED_TARGET libzip)
# stb_image decodes textures (PNG, JPEG, BMP, TGA) for the compiler: a small library, where OpenImageIO
# would load some 260 shared libraries (0.5 s) at every start. The viewer keeps OpenImageIO.
pkg_check_modules(STB REQUIRED IMPORTED_TARGET stb)
find_package(GTest REQUIRED)

# Where the installed OpenArena data lives; tests skip nothing silently: they fail if it is missing.
set(Q3LIGHT_OPENARENA_BASE "/usr/share/games/openarena" CACHE PATH "OpenArena base path (holds baseoa/)")
set(Q3LIGHT_SHARED_TESTMAPS "${CMAKE_SOURCE_DIR}/maps/testmaps" CACHE PATH "Analytic test maps game folder")

include_directories(${CMAKE_SOURCE_DIR})

add_subdirectory(bsp)
add_subdirectory(q3light)
if(Q3LIGHT_VIEWER AND EXISTS ${CMAKE_SOURCE_DIR}/viewer/CMakeLists.txt)
  add_subdirectory(viewer)
endif()
if(Q3LIGHT_FUZZ AND EXISTS ${CMAKE_SOURCE_DIR}/fuzz/CMakeLists.txt)
  add_subdirectory(fuzz)
endif()

enable_testing()
add_subdirectory(tests)
if(EXISTS ${CMAKE_SOURCE_DIR}/bench/CMakeLists.txt)
  add_subdirectory(bench)
endif()
