add_executable(hcrt
  compare_command.cpp
  experiment_command.cpp
  hcrt.cpp
  info_command.cpp
  interrupt.cpp
  progress.cpp
  render_command.cpp
  scanline.cpp
  svg_plot.cpp
)
target_compile_definitions(hcrt PRIVATE HCRT_VERSION="${PROJECT_VERSION}")
target_link_libraries(hcrt PRIVATE hcrt_render_distributed CLI11::CLI11)
