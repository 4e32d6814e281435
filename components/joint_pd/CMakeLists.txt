foothold_add_plugin(joint_pd SOURCES joint_pd.cpp)
