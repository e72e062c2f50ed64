aippms_add_plugin(random SOURCES random_rollout.cpp)
