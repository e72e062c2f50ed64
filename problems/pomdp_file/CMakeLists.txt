aippms_add_plugin(pomdp_file SOURCES pomdp_file.cpp pomdp_model.cpp)
# The shipped models sit in `pomdp_file/` beside the plugin, in the build's plugin folder and in the
# installed one, where the plugin looks for them (file=tiger). The registry loads only regular files of a
# plugin folder, so the subfolder is never mistaken for a plugin.
file(GLOB _pomdp_models CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/models/*.pomdp)
foreach(_model IN LISTS _pomdp_models)
  get_filename_component(_name ${_model} NAME)
  configure_file(${_model} ${AIPPMS_BUILD_PLUGIN_DIR}/pomdp_file/${_name} COPYONLY)
endforeach()
install(FILES ${_pomdp_models} DESTINATION ${AIPPMS_PLUGIN_INSTALL_DIR}/pomdp_file)
