# Loaders of sim/files: shipped files, the bad-input table, defaults, round trips, mutation fuzzing.
walkguide_test(sim_files_test SOURCES files_test.cpp files_fuzz_test.cpp LIBS sim::files)
