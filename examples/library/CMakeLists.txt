# A program that uses mtk as a library, built only against an installed mtk:
#   cmake -S . -B build -DCMAKE_PREFIX_PATH=<mtk prefix> && cmake --build build
#   build/filter_to_glb walk.bvh walk.glb lowpass:cutoff=6
cmake_minimum_required(VERSION 3.25)
project(mtk_library_example LANGUAGES CXX)

find_package(mtk 0.1 REQUIRED)

add_executable(filter_to_glb filter_to_glb.cpp)
target_link_libraries(filter_to_glb PRIVATE mtk::mtk)
