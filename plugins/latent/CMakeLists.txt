aippms_add_plugin(latent SOURCES latent_belief.cpp)
