aippms_add_plugin(clairvoyant SOURCES clairvoyant.cpp)
