aippms_add_plugin(raster SOURCES raster.cpp)
