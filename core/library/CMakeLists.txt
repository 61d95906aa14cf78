# libmtk (mtk::mtk): mtk_core plus every built-in plugin, for programs that use mtk as a
# library (the mtk command and the Python module are two of them). Added after the plugin
# folders, since it carries them; mtk_core itself stays free of any format.
add_library(mtk_library SHARED load_plugins.cpp)
add_library(mtk::mtk ALIAS mtk_library)
target_link_libraries(mtk_library PUBLIC mtk::core PRIVATE mtk::builtins)
set_target_properties(mtk_library PROPERTIES OUTPUT_NAME mtk EXPORT_NAME mtk VERSION ${PROJECT_VERSION} SOVERSION 0 INSTALL_RPATH "$ORIGIN")
install(TARGETS mtk_library EXPORT mtkTargets LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
