aippms_add_plugin(rocksample SOURCES rocksample.cpp)
