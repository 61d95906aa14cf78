find_package(CLI11 REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)  # mtk view --serve
add_executable(mtk
  main.cpp
  input.cpp
  convert.cpp
  filter.cpp
  info.cpp
  plugins.cpp
  bench.cpp
  synth.cpp
  train.cpp
  eval.cpp
  features.cpp
  tasks.cpp
  timings.cpp
  render.cpp
  plot.cpp
  view.cpp
)
target_compile_definitions(mtk PRIVATE MTK_VERSION="${PROJECT_VERSION}")
target_link_libraries(mtk PRIVATE mtk::mtk mtk_bench_baselines CLI11::CLI11 PkgConfig::HTTPLIB Threads::Threads)
install(TARGETS mtk RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
