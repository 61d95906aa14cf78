# Baselines that `mtk bench` measures mtk against in the same run (peers, not plugins).
find_package(assimp REQUIRED)
add_library(mtk_bench_baselines STATIC baselines.cpp)
target_include_directories(mtk_bench_baselines PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
# Assimp's headers only: its library is opened at run time (dlopen), so the installed mtk
# does not link Assimp for the benchmark.
target_include_directories(mtk_bench_baselines PRIVATE $<TARGET_PROPERTY:assimp::assimp,INTERFACE_INCLUDE_DIRECTORIES>)
target_compile_definitions(mtk_bench_baselines PRIVATE MTK_ASSIMP_LIBRARY="$<TARGET_SONAME_FILE_NAME:assimp::assimp>")
target_link_libraries(mtk_bench_baselines PRIVATE ${CMAKE_DL_LIBS})
