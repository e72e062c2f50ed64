aippms_add_plugin(pomcpow SOURCES pomcpow.cpp)
