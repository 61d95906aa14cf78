# Turns a MODULE library into an mtk plugin: the entry symbol that MTK_PLUGIN() defines,
# nothing else exported, named mtk_<name>.so. Used in this tree and installed with the SDK.
include_guard(GLOBAL)

function(mtk_configure_plugin_module target name)
  target_compile_definitions(${target} PRIVATE MTK_PLUGIN_AS_MODULE)
  target_link_libraries(${target} PRIVATE mtk::core)
  set_target_properties(${target} PROPERTIES PREFIX "" OUTPUT_NAME "mtk_${name}"
    CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
endfunction()
