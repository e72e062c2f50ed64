aippms_add_plugin(despot SOURCES despot.cpp)
