aippms_add_plugin(discrete SOURCES discrete_belief.cpp)
