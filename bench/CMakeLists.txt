# Baselines that `mtk bench` measures mtk against in the same run (peers, not plugins).
find_package(assimp REQUIRED)
add_library(mtk_bench_baselines STATIC baselines.cpp)
target_include_directories(mtk_bench_baselines PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(mtk_bench_baselines PRIVATE assimp::assimp)
