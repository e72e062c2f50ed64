add_executable(rover_exact rover_exact.cpp)
target_link_libraries(rover_exact PRIVATE aippms_host Boost::program_options)
