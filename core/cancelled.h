#pragma once
// What render_image (and the radiosity pre-pass it starts) throws when it is cancelled.

#include <stdexcept>

namespace hcrt {

class RenderCancelled : public std::runtime_error {
  public:
    RenderCancelled() : std::runtime_error("the render was cancelled") {}
};

}  // namespace hcrt
