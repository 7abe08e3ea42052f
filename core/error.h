#pragma once
// Errors in hcrt.
//
// Bad input is the user's error: it is thrown as one exception type, InputError, that carries
// the file, the place in it (a JSON path such as `objects[3].vertices[2]`, `line 12` of an OBJ
// file, or a command-line option) and what is wrong. apps/ catches it once, prints one line and
// exits with status 2, writing no output.
//
// Broken invariants are bugs, not input errors: see core/check.h.

#include <stdexcept>
#include <string>

namespace hcrt {

class InputError : public std::runtime_error {
  public:
    // `file` may be empty (e.g. a command-line option), `where` may be empty (the whole file).
    InputError(std::string file, std::string where, std::string what);

    const std::string& file() const { return m_file; }
    const std::string& where() const { return m_where; }
    const std::string& what_wrong() const { return m_what; }

  private:
    std::string m_file;
    std::string m_where;
    std::string m_what;
};

// Formats "file: where: what" leaving out empty parts.
std::string format_input_error(const std::string& file, const std::string& where,
                               const std::string& what);

}  // namespace hcrt
