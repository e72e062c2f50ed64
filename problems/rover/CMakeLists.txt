aippms_add_plugin(rover SOURCES rover.cpp perfect_information.cpp)
