# mtk_motion_ops: the clip operations that filter plugins and the VRNN share, with typed
# parameters (resample(clip, fps), retarget(clip, map)), and the 19-joint feature rig
# defined once. A library, not a plugin: the resample, retarget, units and axis filters
# wrap it for the command line and the VRNN links it, so that dependency is one CMake and
# include edge instead of filter names and option strings looked up at run time.
# include/mtk/support/ holds header-only helpers more than one plugin needs (Cairo output).
add_library(mtk_motion_ops STATIC src/feature_rig.cpp src/resample.cpp src/retarget.cpp src/frame_of_reference.cpp src/root_motion.cpp src/contacts.cpp src/character.cpp src/rig_matching.cpp src/body_mesh.cpp)
add_library(mtk::motion_ops ALIAS mtk_motion_ops)
target_include_directories(mtk_motion_ops PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}/include")
target_link_libraries(mtk_motion_ops PUBLIC mtk::core)
