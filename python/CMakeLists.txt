# The Python module (import mtk): pybind11 over libmtk. Built when pybind11 and Python's
# headers are found (Debian: pybind11-dev, python3-dev); -DMTK_BUILD_PYTHON=OFF turns it
# off. From the build tree: PYTHONPATH=build/python /usr/bin/python3 -c 'import mtk'.
find_package(Python3 3.9 COMPONENTS Interpreter Development.Module)
find_package(pybind11 2.6 CONFIG QUIET)
if(NOT Python3_FOUND OR NOT pybind11_FOUND)
  message(WARNING "the Python module is not built: it needs pybind11 and Python's headers (pybind11-dev python3-dev; scripts/install-deps.sh installs them)")
  return()
endif()

# Where `cmake --install` puts the package: Debian's site folder under the prefix given at
# install time (/usr/lib/python3/dist-packages for /usr, the .deb's prefix;
# <prefix>/lib/python3.X/dist-packages otherwise, as /usr/local is on Debian's path), or
# MTK_PYTHON_INSTALL_DIR. Both are four levels below the prefix, as the module's RPATH expects.
set(MTK_PYTHON_INSTALL_DIR "" CACHE PATH "install folder of the mtk package, relative to the prefix (empty: Debian's site folder)")
set(versioned_dir "lib/python${Python3_VERSION_MAJOR}.${Python3_VERSION_MINOR}/dist-packages")
if(MTK_PYTHON_INSTALL_DIR STREQUAL "")
  install(CODE "if(CMAKE_INSTALL_PREFIX STREQUAL \"/usr\")
    set(MTK_PYTHON_DIR lib/python3/dist-packages)
  else()
    set(MTK_PYTHON_DIR ${versioned_dir})
  endif()")
  set(python_dir "\${MTK_PYTHON_DIR}")
else()
  set(python_dir "${MTK_PYTHON_INSTALL_DIR}")
endif()
set(rpath_from "${versioned_dir}")
if(NOT MTK_PYTHON_INSTALL_DIR STREQUAL "")
  set(rpath_from "${MTK_PYTHON_INSTALL_DIR}")
endif()
file(RELATIVE_PATH MTK_PYTHON_TO_LIBDIR "/prefix/${rpath_from}/mtk" "/prefix/${CMAKE_INSTALL_LIBDIR}")

pybind11_add_module(mtk_python MODULE src/module.cpp)
set(package_dir "${CMAKE_BINARY_DIR}/python/mtk")
set_target_properties(mtk_python PROPERTIES OUTPUT_NAME _mtk LIBRARY_OUTPUT_DIRECTORY "${package_dir}"
  # The installed module finds libmtk through the first entry, the built one (python/mtk/
  # of the build tree) through the second: one RUNPATH serves both, so none is edited at
  # install (CMake's editing pads it with empty elements, which mean the current folder).
  INSTALL_RPATH "$ORIGIN/${MTK_PYTHON_TO_LIBDIR};$ORIGIN/../../${CMAKE_INSTALL_LIBDIR}")
# mtk.features() calls the VRNN's feature code that libmtk carries, compiled as that plugin is.
target_include_directories(mtk_python PRIVATE ${CMAKE_SOURCE_DIR}/plugins/vrnn/src ${CMAKE_SOURCE_DIR}/ops/include)
target_link_libraries(mtk_python PRIVATE mtk::mtk mtk_vrnn_flags)
target_compile_definitions(mtk_python PRIVATE MTK_VERSION="${PROJECT_VERSION}")
# The pure-Python part of the package, its type stubs and their marker (PEP 561) sit beside
# the extension, so one PYTHONPATH works; copied again whenever one of them changes.
set(package_files "")
foreach(file __init__.py __init__.pyi py.typed)
  add_custom_command(OUTPUT "${package_dir}/${file}" COMMAND ${CMAKE_COMMAND} -E copy "${CMAKE_CURRENT_SOURCE_DIR}/mtk/${file}" "${package_dir}/${file}"
                     DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/mtk/${file}")
  list(APPEND package_files "${package_dir}/${file}")
endforeach()
add_custom_target(mtk_python_files ALL DEPENDS ${package_files})
add_dependencies(mtk_python mtk_python_files)
set(MTK_PYTHON_EXECUTABLE "${Python3_EXECUTABLE}" CACHE INTERNAL "the interpreter the module is built for")
set(MTK_PYTHON_VERSION "${Python3_VERSION_MAJOR}.${Python3_VERSION_MINOR}" CACHE INTERNAL "its version (the .deb depends on it)")

install(TARGETS mtk_python LIBRARY DESTINATION "${python_dir}/mtk")
install(FILES mtk/__init__.py mtk/__init__.pyi mtk/py.typed DESTINATION "${python_dir}/mtk")
