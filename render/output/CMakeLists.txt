# The box queue: item-buffer boxes handed out in order, their pixels streamed to the output.
add_library(hcrt_render_output STATIC box_queue.cpp checkpoint.cpp)
target_link_libraries(hcrt_render_output PUBLIC hcrt_core)
