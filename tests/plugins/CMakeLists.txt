# Outside plugins the loader must accept or refuse. Built as modules like a third party would.
set(dir "${CMAKE_CURRENT_BINARY_DIR}")
# The SDK's own module settings (cmake/mtkPlugin.cmake), under the test's file name.
function(mtk_test_plugin name)
  add_library(${name} MODULE ${ARGN})
  mtk_configure_plugin_module(${name} ${name})
  # No RUNPATH: a plugin uses the libmtk_core of the process that loads it.
  set_target_properties(${name} PROPERTIES OUTPUT_NAME ${name} LIBRARY_OUTPUT_DIRECTORY "${dir}" INSTALL_RPATH "")
endfunction()
mtk_test_plugin(good_plugin good_plugin.cpp)
mtk_test_plugin(wrong_abi_plugin wrong_abi_plugin.cpp)
mtk_test_plugin(throwing_plugin throwing_plugin.cpp)
mtk_test_plugin(clashing_plugin clashing_plugin.cpp)
# In a folder of its own: only the tests that want a crashing importer load it.
mtk_test_plugin(hostile_plugin hostile/hostile_plugin.cpp)
set_target_properties(hostile_plugin PROPERTIES LIBRARY_OUTPUT_DIRECTORY "${dir}/hostile")
# Its entry function throws; in its own folder too.
mtk_test_plugin(throwing_entry_plugin entry/throwing_entry_plugin.cpp)
set_target_properties(throwing_entry_plugin PROPERTIES LIBRARY_OUTPUT_DIRECTORY "${dir}/entry")
# A shared library that is not an mtk plugin at all.
add_library(not_a_plugin MODULE not_a_plugin.cpp)
set_target_properties(not_a_plugin PROPERTIES PREFIX "" LIBRARY_OUTPUT_DIRECTORY "${dir}" INSTALL_RPATH "")
add_custom_target(mtk_test_plugins DEPENDS good_plugin wrong_abi_plugin throwing_plugin clashing_plugin not_a_plugin hostile_plugin throwing_entry_plugin)
# A file with the .so extension that is not a library.
file(WRITE "${dir}/garbage.so" "this is not an ELF file\n")
