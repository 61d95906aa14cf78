mtk_add_plugin(asf_amc SOURCES asf_amc_plugin.cpp asf_reader.cpp amc_reader.cpp)
