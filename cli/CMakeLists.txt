find_package(CLI11 REQUIRED)
add_executable(mtk
  main.cpp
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
  render.cpp
  plot.cpp
)
target_compile_definitions(mtk PRIVATE MTK_VERSION="${PROJECT_VERSION}")
target_link_libraries(mtk PRIVATE mtk::core mtk::builtins mtk_bench_baselines CLI11::CLI11 Threads::Threads)
install(TARGETS mtk RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
