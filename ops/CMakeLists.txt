# mtk_ops (mtk::ops): the operations on clips that filter plugins and the VRNN share, with
# typed parameters (resample(clip, fps), retarget(clip, map)), and the 19-joint feature rig
# defined once. A library, not a plugin: the resample, retarget, units, axis, contacts and
# root-motion filters wrap it for the command line and the VRNN links it, so that
# dependency is one CMake and include edge instead of filter names and option strings
# looked up at run time.
add_library(mtk_ops STATIC src/feature_rig.cpp src/resample.cpp src/retarget.cpp src/frame_of_reference.cpp src/root_motion.cpp
                           src/contacts.cpp src/character.cpp src/rig_matching.cpp src/key_reduction.cpp src/positions_solve.cpp
                           src/humanml3d.cpp src/smpl_rig.cpp src/marker_sets.cpp)
add_library(mtk::ops ALIAS mtk_ops)
target_include_directories(mtk_ops PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}/include")
target_link_libraries(mtk_ops PUBLIC mtk::core)
