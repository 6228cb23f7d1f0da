walkguide_test(geometry_test SOURCES geometry_test.cpp LIBS guidance::geometry)
