# libFuzzer targets for every parser of the format library (docs/reliability.md). Configure with clang:
#   CC=clang-14 CXX=clang++-14 cmake -S . -B build-fuzz -G Ninja -DQ3LIGHT_FUZZ=ON -DQ3LIGHT_VIEWER=OFF
#   cmake --build build-fuzz --target fuzz_all
# scripts/fuzz.sh does both, builds the seed corpora (fuzz/make_corpus.sh) and runs each target.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(WARNING "Q3LIGHT_FUZZ needs clang (libFuzzer); the fuzz targets are not built with ${CMAKE_CXX_COMPILER_ID}")
  return()
endif()

set(Q3FUZZ_SANITIZERS address,undefined)
set(Q3FUZZ_COMPILE_FLAGS -fsanitize=fuzzer-no-link,${Q3FUZZ_SANITIZERS} -fno-sanitize-recover=undefined
    -fno-omit-frame-pointer -g)

# The format library again, instrumented for coverage and the sanitizers (the q3bsp of the rest of the
# build stays as it is), with the harness that the regression test shares.
file(GLOB Q3FUZZ_BSP_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/bsp/*.cpp)
add_library(q3bsp_fuzz STATIC ${Q3FUZZ_BSP_SOURCES} harness.cpp)
target_compile_options(q3bsp_fuzz PRIVATE ${Q3FUZZ_COMPILE_FLAGS})
target_link_libraries(q3bsp_fuzz PUBLIC glm::glm PkgConfig::LIBZIP PkgConfig::STB)

set(Q3FUZZ_TARGETS bsp entities map srf shader pk3 image)
set(Q3FUZZ_BINARIES "")
foreach(target ${Q3FUZZ_TARGETS})
  add_executable(fuzz_${target} fuzz_target.cpp)
  target_compile_definitions(fuzz_${target} PRIVATE Q3FUZZ_TARGET="${target}")
  target_compile_options(fuzz_${target} PRIVATE ${Q3FUZZ_COMPILE_FLAGS})
  target_link_options(fuzz_${target} PRIVATE -fsanitize=fuzzer,${Q3FUZZ_SANITIZERS})
  target_link_libraries(fuzz_${target} PRIVATE q3bsp_fuzz)
  list(APPEND Q3FUZZ_BINARIES fuzz_${target})
endforeach()
add_custom_target(fuzz_all DEPENDS ${Q3FUZZ_BINARIES})
