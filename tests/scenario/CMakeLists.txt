walkguide_test(scenario_test SOURCES scenario_test.cpp LIBS sim::world sim::files)
