aippms_add_plugin(isrs SOURCES isrs.cpp tour_search.cpp)
