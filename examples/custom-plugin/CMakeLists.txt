# An outside plugin project, built only against an installed mtk SDK:
#   cmake -S . -B build -DCMAKE_PREFIX_PATH=<mtk prefix> && cmake --build build
#   MTK_PLUGIN_PATH=$PWD/build mtk plugins
cmake_minimum_required(VERSION 3.25)
project(mtk_custom_plugin LANGUAGES CXX)

find_package(mtk 0.1 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)

mtk_add_plugin(studio SOURCES studio_plugin.cpp LIBRARIES nlohmann_json::nlohmann_json)
