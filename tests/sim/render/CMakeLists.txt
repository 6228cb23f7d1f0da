# Renderer: projection within 0.5 px, occlusion, shading, determinism, robustness; PNGs for a look.
walkguide_test(sim_render_test SOURCES render_test.cpp projection_test.cpp LIBS sim::render opencv_imgcodecs)
target_compile_definitions(sim_render_test PRIVATE WALKGUIDE_ARTIFACT_DIR="${CMAKE_BINARY_DIR}/artifacts")
walkguide_bench(bench_render SOURCES bench_render.cpp LIBS sim::render)
