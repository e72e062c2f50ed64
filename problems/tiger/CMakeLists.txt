aippms_add_plugin(tiger SOURCES tiger.cpp)
