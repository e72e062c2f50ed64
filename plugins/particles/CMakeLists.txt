aippms_add_plugin(particles SOURCES particles.cpp)
