aippms_add_plugin(hindsight SOURCES hindsight.cpp)
