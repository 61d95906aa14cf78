# The one helper that builds an mtk plugin, in this tree and in outside projects (it is
# installed with the SDK and included by mtkConfig.cmake):
#
#   mtk_add_plugin(<name> SOURCES <files>... [LIBRARIES <targets>...] [INCLUDES <dirs>...]
#                  [MODULE | EMBEDDED])
#
# EMBEDDED links the plugin into libmtk (the default inside mtk's own build, which sets
# MTK_EMBED_PLUGINS); MODULE builds the loadable mtk_<name>.so (the default everywhere else).
# The target is mtk_plugin_<name> either way; the MTK_PLUGIN() macro in
# <mtk/plugin/abi.hpp> picks the entry symbol to match.
include_guard(GLOBAL)

# Turns a MODULE library into an mtk plugin: the entry symbol that MTK_PLUGIN() defines,
# nothing else exported, named mtk_<name>.so.
function(mtk_configure_plugin_module target name)
  target_compile_definitions(${target} PRIVATE MTK_PLUGIN_AS_MODULE)
  target_link_libraries(${target} PRIVATE mtk::core)
  target_compile_features(${target} PRIVATE cxx_std_20)
  set_target_properties(${target} PROPERTIES PREFIX "" OUTPUT_NAME "mtk_${name}"
    CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
endfunction()

function(mtk_add_plugin name)
  cmake_parse_arguments(ARG "MODULE;EMBEDDED" "" "SOURCES;LIBRARIES;INCLUDES" ${ARGN})
  set(target mtk_plugin_${name})
  set(embedded ${MTK_EMBED_PLUGINS})
  if(ARG_MODULE)
    set(embedded OFF)
  elseif(ARG_EMBEDDED)
    set(embedded ON)
  endif()
  if(embedded)
    add_library(${target} STATIC ${ARG_SOURCES})
    set_property(GLOBAL APPEND PROPERTY MTK_BUILTIN_PLUGINS ${name})
    target_link_libraries(${target} PUBLIC mtk::core)
  else()
    add_library(${target} MODULE ${ARG_SOURCES})
    mtk_configure_plugin_module(${target} ${name})
    if(MTK_EMBED_PLUGINS)  # a module of mtk's own: beside the others, and installed
      # libmtk_core is two folders up (<libdir>/mtk/plugins); the process has it loaded anyway.
      set_target_properties(${target} PROPERTIES LIBRARY_OUTPUT_DIRECTORY "${CMAKE_LIBRARY_OUTPUT_DIRECTORY}/mtk/plugins"
        INSTALL_RPATH "$ORIGIN/../..")
      install(TARGETS ${target} LIBRARY DESTINATION ${MTK_PLUGIN_INSTALL_DIR})
    endif()
  endif()
  if(ARG_LIBRARIES)
    target_link_libraries(${target} PRIVATE ${ARG_LIBRARIES})
  endif()
  # In mtk's own tree, where each plugin lives: mtk_check_plugin_independence() reads it.
  set_property(GLOBAL APPEND PROPERTY MTK_PLUGIN_FOLDERS "${name}=${CMAKE_CURRENT_SOURCE_DIR}")
  if(ARG_INCLUDES)
    target_include_directories(${target} PUBLIC ${ARG_INCLUDES})
  endif()
endfunction()
