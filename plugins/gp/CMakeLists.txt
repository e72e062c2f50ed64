aippms_add_plugin(gp SOURCES gp_belief.cpp)
