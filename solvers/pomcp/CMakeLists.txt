aippms_add_plugin(pomcp SOURCES pomcp.cpp)
