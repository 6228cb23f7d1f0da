walkguide_test(sim_world_test SOURCES world_test.cpp LIBS sim::world sim::files sim::render)
walkguide_bench(bench_run SOURCES bench_run.cpp LIBS sim::world sim::files)
