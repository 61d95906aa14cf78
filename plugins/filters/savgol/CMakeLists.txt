mtk_add_plugin(savgol SOURCES savgol.cpp)
