aippms_add_plugin(problem SOURCES problem_rollout.cpp)
