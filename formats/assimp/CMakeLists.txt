# Everything else with a skeleton and keys (FBX, COLLADA, glTF/GLB, X, MD5, ...), read
# through Assimp and resampled to frames.
find_package(assimp REQUIRED)
mtk_add_plugin(assimp SOURCES assimp_plugin.cpp assimp_reader.cpp LIBRARIES assimp::assimp)
