aippms_add_plugin(gcb SOURCES gcb_rollout.cpp)
