# libFuzzer harnesses, one executable per target (MTK_BUILD_FUZZERS=ON, clang): fuzz_bvh,
# fuzz_asf, fuzz_amc, fuzz_vrnn_model, fuzz_exr, fuzz_glb, fuzz_gltf, fuzz_scene_checks, fuzz_positions, fuzz_fbx, fuzz_c3d.
# scripts/fuzz.sh builds and runs them.
find_package(ZLIB REQUIRED)
foreach(target bvh asf amc vrnn_model exr glb gltf scene_checks positions fbx c3d)
  add_executable(fuzz_${target} fuzz_main.cpp targets.cpp)
  target_compile_definitions(fuzz_${target} PRIVATE MTK_FUZZ_TARGET="${target}"
    MTK_FUZZ_SKELETON="${CMAKE_SOURCE_DIR}/examples/data/01.asf")
  target_include_directories(fuzz_${target} PRIVATE ${CMAKE_SOURCE_DIR}/plugins/vrnn/src ${CMAKE_SOURCE_DIR}/formats/assimp)
  target_link_libraries(fuzz_${target} PRIVATE mtk::core mtk::builtins mtk_vrnn_flags ZLIB::ZLIB)
  target_link_options(fuzz_${target} PRIVATE -fsanitize=fuzzer)
endforeach()
