walkguide_test(scenario_test SOURCES scenario_test.cpp LIBS sim::world sim::files)
walkguide_test(boundary_test SOURCES boundary_test.cpp LIBS guidance::cycle guidance::perception sim::render sim::world sim::files)
walkguide_test(cut_search_test SOURCES cut_search_test.cpp LIBS guidance::cycle sim::files)
