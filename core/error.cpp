#include "core/error.h"

namespace hcrt {

std::string format_input_error(const std::string& file, const std::string& where,
                               const std::string& what) {
    std::string s;
    s.reserve(file.size() + where.size() + what.size() + 4);
    for (const std::string* part : {&file, &where}) {
        if (part->empty()) continue;
        s.append(*part);
        s.append(": ");
    }
    s.append(what);
    return s;
}

InputError::InputError(std::string file, std::string where, std::string what)
    : std::runtime_error(format_input_error(file, where, what)),
      m_file(std::move(file)),
      m_where(std::move(where)),
      m_what(std::move(what)) {}

}  // namespace hcrt
