aippms_add_plugin(survey SOURCES survey.cpp graph_file.cpp)
