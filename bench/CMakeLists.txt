# Benchmarks: programs that print figures (not tests); the scripts beside them are run by hand
# (light_bench.sh: both tools side by side; error_bench.sh: run time against true error). bounce_bench
# sweeps the radiosity solver's rays per patch and patch size against a cached converged reference
# (docs/performance.md); plot_bounce.py draws its CSV as an SVG. bounced_light compares two tools' bounced
# light on the same points (docs/radiosity.md).
add_executable(bounce_bench bounce_bench.cpp)
target_link_libraries(bounce_bench PRIVATE q3lightcore)
target_compile_definitions(bounce_bench PRIVATE Q3LIGHT_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
                                                Q3LIGHT_BINARY_DIR="${CMAKE_BINARY_DIR}")
# bounced_light: the light each tool's bounce adds on the same points (four lit BSPs of one map).
if(TARGET q3diff)
  add_executable(bounced_light bounced_light.cpp)
  target_link_libraries(bounced_light PRIVATE q3diff)
endif()
