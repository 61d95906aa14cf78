mtk_add_plugin(csv SOURCES csv_exporter.cpp)
