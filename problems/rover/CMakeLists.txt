aippms_add_plugin(rover SOURCES rover.cpp)
