aippms_add_plugin(mcts_dpw SOURCES mcts_dpw.cpp)
