# Everything else with a skeleton and keys (FBX, COLLADA, glTF/GLB, X, MD5, ...), read
# through Assimp and resampled to frames.
# A glTF's JSON is checked by mtk before Assimp reads it (nlohmann_json).
find_package(assimp REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(ZLIB REQUIRED)  # inflating FBX key times to check them
mtk_add_plugin(assimp SOURCES assimp_plugin.cpp assimp_reader.cpp gltf_checks.cpp structure_checks.cpp LIBRARIES assimp::assimp nlohmann_json::nlohmann_json ZLIB::ZLIB)
