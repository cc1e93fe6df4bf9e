# Benchmarks: programs that print figures (not tests); the scripts beside them are run by hand
# (light_bench.sh: both tools side by side; error_bench.sh: run time against true error). bounce_bench
# sweeps the radiosity solver's rays per patch and patch size against a cached converged reference
# (docs/performance.md); plot_bounce.py draws its CSV as an SVG.
add_executable(bounce_bench bounce_bench.cpp)
target_link_libraries(bounce_bench PRIVATE q3lightcore)
target_compile_definitions(bounce_bench PRIVATE Q3LIGHT_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
                                                Q3LIGHT_BINARY_DIR="${CMAKE_BINARY_DIR}")
