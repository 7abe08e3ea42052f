// PLY meshes (Turk's polygon file format), ASCII and binary in either byte order: the vertex
// element's x, y, z; faces from the face element's vertex_indices (or vertex_index) list;
// triangle strips from a tristrips element's vertex_indices list, where -1 restarts the strip.
// Other elements and properties are read past. Every count is checked against the bytes left
// before anything is allocated for it.

#include <algorithm>
#include <bit>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <optional>
#include <utility>

#include "core/error.h"
#include "core/mesh/mesh.h"

namespace hcrt {
namespace {

enum class Scalar { i8, u8, i16, u16, i32, u32, f32, f64 };

int scalar_size(Scalar s) {
    switch (s) {
        case Scalar::i8:
        case Scalar::u8:
            return 1;
        case Scalar::i16:
        case Scalar::u16:
            return 2;
        case Scalar::i32:
        case Scalar::u32:
        case Scalar::f32:
            return 4;
        case Scalar::f64:
            return 8;
    }
    return 0;
}

bool is_integer(Scalar s) {
    return s != Scalar::f32 && s != Scalar::f64;
}

// The values an integer type holds (floats: any).
std::pair<double, double> integer_range(Scalar s) {
    switch (s) {
        case Scalar::i8:
            return {-128.0, 127.0};
        case Scalar::u8:
            return {0.0, 255.0};
        case Scalar::i16:
            return {-32768.0, 32767.0};
        case Scalar::u16:
            return {0.0, 65535.0};
        case Scalar::i32:
            return {-2147483648.0, 2147483647.0};
        case Scalar::u32:
            return {0.0, 4294967295.0};
        case Scalar::f32:
        case Scalar::f64:
            break;
    }
    return {-std::numeric_limits<double>::infinity(), std::numeric_limits<double>::infinity()};
}

// An index as read (an integer of any PLY type, exactly a double), for messages.
std::string index_text(double v) {
    if (std::abs(v) < 9e18) return std::to_string(static_cast<int64_t>(v));
    char text[32];
    std::snprintf(text, sizeof text, "%.17g", v);
    return text;
}

struct Property {
    std::string name;
    Scalar type = Scalar::f32;
    bool is_list = false;
    Scalar count_type = Scalar::u8;
};

struct Element {
    std::string name;
    uint64_t count = 0;
    std::vector<Property> properties;
    uint64_t header_line = 0;
};

enum class Encoding { ascii, little, big };

class PlyReader {
  public:
    PlyReader(const std::string& bytes, std::string file)
        : m_bytes(bytes), m_file(std::move(file)) {}

    MeshData read() {
        read_header();
        const Element* vertex = find("vertex");
        if (!vertex) fail("the header", "there is no 'vertex' element");
        m_vertex_count = vertex->count;
        m_mesh.groups.push_back({"face", kind()});
        m_mesh.groups.push_back({"strip", kind()});
        for (const Element& e : m_elements) {
            if (e.name == "vertex") {
                read_vertices(e);
            } else if (e.name == "face" || e.name == "tristrips") {
                read_faces(e, e.name == "tristrips");
            } else {
                for (uint64_t i = 0; i < e.count; ++i)
                    skip_element(e, i);
            }
        }
        if (m_mesh.faces.empty())
            fail("", "the mesh has no faces (no 'face' or 'tristrips' element with any)");
        return std::move(m_mesh);
    }

  private:
    MeshLocation kind() const {
        return m_encoding == Encoding::ascii ? MeshLocation::line : MeshLocation::element;
    }

    [[noreturn]] void fail(const std::string& where, const std::string& what) const {
        throw InputError(m_file, where, what);
    }

    const Element* find(const std::string& name) const {
        for (const Element& e : m_elements)
            if (e.name == name) return &e;
        return nullptr;
    }

    static std::optional<Scalar> parse_scalar(const std::string& t) {
        if (t == "char" || t == "int8") return Scalar::i8;
        if (t == "uchar" || t == "uint8") return Scalar::u8;
        if (t == "short" || t == "int16") return Scalar::i16;
        if (t == "ushort" || t == "uint16") return Scalar::u16;
        if (t == "int" || t == "int32") return Scalar::i32;
        if (t == "uint" || t == "uint32") return Scalar::u32;
        if (t == "float" || t == "float32") return Scalar::f32;
        if (t == "double" || t == "float64") return Scalar::f64;
        return std::nullopt;
    }

    // The header: one statement a line, up to end_header.
    void read_header() {
        uint64_t line = 0;
        size_t pos = 0;
        bool have_format = false;
        for (;;) {
            const size_t end = m_bytes.find('\n', pos);
            if (end == std::string::npos) fail("the header", "the header has no 'end_header' line");
            ++line;
            std::string text = m_bytes.substr(pos, end - pos);
            if (!text.empty() && text.back() == '\r') text.pop_back();
            pos = end + 1;
            const std::string where = "line " + std::to_string(line);
            std::vector<std::string> w;
            for (size_t i = 0; i < text.size();) {
                while (i < text.size() && (text[i] == ' ' || text[i] == '\t'))
                    ++i;
                size_t j = i;
                while (j < text.size() && text[j] != ' ' && text[j] != '\t')
                    ++j;
                if (j > i) w.push_back(text.substr(i, j - i));
                i = j;
            }
            if (line == 1) continue;  // "ply", checked by the caller
            if (w.empty() || w[0] == "comment" || w[0] == "obj_info") continue;
            if (w[0] == "end_header") break;
            if (w[0] == "format") {
                if (w.size() != 3)
                    fail(where,
                         "expected 'format ascii|binary_little_endian|binary_big_endian 1.0'");
                if (w[1] == "ascii")
                    m_encoding = Encoding::ascii;
                else if (w[1] == "binary_little_endian")
                    m_encoding = Encoding::little;
                else if (w[1] == "binary_big_endian")
                    m_encoding = Encoding::big;
                else
                    fail(where, "unknown PLY format '" + w[1] + "'");
                have_format = true;
            } else if (w[0] == "element") {
                if (w.size() != 3) fail(where, "expected 'element NAME COUNT'");
                Element e;
                e.name = w[1];
                e.header_line = line;
                char* stop = nullptr;
                errno = 0;
                const unsigned long long n = std::strtoull(w[2].c_str(), &stop, 10);
                if (*stop != '\0' || w[2][0] == '-' || errno == ERANGE) {
                    fail(where, "the element count '" + w[2] + "' is not a count");
                }
                e.count = n;
                m_elements.push_back(e);
            } else if (w[0] == "property") {
                if (m_elements.empty()) fail(where, "a property before any element");
                Property p;
                if (w.size() == 5 && w[1] == "list") {
                    const auto c = parse_scalar(w[2]), t = parse_scalar(w[3]);
                    if (!c || !is_integer(*c))
                        fail(where,
                             "a list's count type must be an integer type, not '" + w[2] + "'");
                    if (!t) fail(where, "unknown property type '" + w[3] + "'");
                    p.is_list = true;
                    p.count_type = *c;
                    p.type = *t;
                    p.name = w[4];
                } else if (w.size() == 3) {
                    const auto t = parse_scalar(w[1]);
                    if (!t) fail(where, "unknown property type '" + w[1] + "'");
                    p.type = *t;
                    p.name = w[2];
                } else {
                    fail(where,
                         "expected 'property TYPE NAME' or 'property list COUNT_TYPE TYPE NAME'");
                }
                m_elements.back().properties.push_back(p);
            } else {
                fail(where, "unknown header statement '" + w[0] + "'");
            }
        }
        if (!have_format) fail("the header", "the header has no 'format' line");
        m_pos = pos;
        m_line = line + 1;
        // Each element takes at least one byte per scalar (binary) or two per value (ASCII):
        // a count the rest of the file cannot hold is caught before anything is allocated.
        const uint64_t left = m_bytes.size() - m_pos;
        for (const Element& e : m_elements) {
            // (An element of no properties holds nothing: a count of them would be read as
            // that many empty entries, for nothing.)
            if (e.properties.empty() && e.count > 0) {
                fail("line " + std::to_string(e.header_line), "the element '" + e.name + "' has " +
                                                                  std::to_string(e.count) +
                                                                  " entries but no properties");
            }
            uint64_t least = 0;
            for (const Property& p : e.properties)
                least += m_encoding == Encoding::ascii
                             ? 2
                             : (p.is_list ? scalar_size(p.count_type) : scalar_size(p.type));
            if (least > 0 && e.count > left / least) {
                fail("line " + std::to_string(e.header_line),
                     "the element '" + e.name + "' claims " + std::to_string(e.count) +
                         " entries, more than the file's remaining " + std::to_string(left) +
                         " bytes can hold");
            }
        }
    }

    // Where the element being read starts, for messages.
    std::string where(const Element& e, uint64_t i) const {
        if (m_encoding == Encoding::ascii) return "line " + std::to_string(m_element_line);
        return e.name + " " + std::to_string(i + 1) + " (byte " + std::to_string(m_element_byte) +
               ")";
    }

    void begin_element() {
        if (m_encoding == Encoding::ascii) {
            skip_space();
            m_element_line = m_line;
        }
        m_element_byte = m_pos;
    }

    void skip_space() {
        while (m_pos < m_bytes.size()) {
            const char c = m_bytes[m_pos];
            if (c == '\n')
                ++m_line;
            else if (c != ' ' && c != '\t' && c != '\r')
                break;
            ++m_pos;
        }
    }

    // One value of type `t`, as a double (every PLY scalar fits one exactly).
    double value(Scalar t, const Element& e, uint64_t i) {
        if (m_encoding == Encoding::ascii) {
            skip_space();
            size_t end = m_pos;
            while (end < m_bytes.size() && !std::isspace(static_cast<unsigned char>(m_bytes[end])))
                ++end;
            if (end == m_pos) fail(where(e, i), "the file ends inside this " + e.name);
            const char* first = m_bytes.data() + m_pos;
            const char* last = m_bytes.data() + end;
            const std::string_view word(first, static_cast<size_t>(last - first));
            m_pos = end;
            if (*first == '+') ++first;
            double v = 0.0;
            const auto [ptr, ec] = std::from_chars(first, last, v);
            if (ec == std::errc::result_out_of_range) {
                // strtod tells overflow (infinite) from underflow (zero).
                v = std::strtod(std::string(word).c_str(), nullptr);
            } else if (ec != std::errc() || ptr != last) {
                fail(where(e, i), "'" + std::string(word) + "' is not a number");
            }
            if (is_integer(t) && v != std::floor(v)) {
                fail(where(e, i), "'" + std::string(word) + "' is not an integer");
            }
            // Text can hold any number; the property's type says which it may be.
            const auto [lo, hi] = integer_range(t);
            if (is_integer(t) && !(v >= lo && v <= hi)) {
                fail(where(e, i), "'" + std::string(word) + "' is out of range for its type (" +
                                      index_text(lo) + " to " + index_text(hi) + ")");
            }
            return v;
        }
        const int n = scalar_size(t);
        if (m_pos + n > m_bytes.size()) {
            fail(where(e, i), "the file ends inside this " + e.name + " (it is cut short)");
        }
        unsigned char b[8];
        std::memcpy(b, m_bytes.data() + m_pos, n);
        m_pos += n;
        const bool swap =
            (m_encoding == Encoding::big) != (std::endian::native == std::endian::big);
        if (swap) std::reverse(b, b + n);
        switch (t) {
            case Scalar::i8:
                return static_cast<int8_t>(b[0]);
            case Scalar::u8:
                return b[0];
            case Scalar::i16: {
                int16_t v;
                std::memcpy(&v, b, 2);
                return v;
            }
            case Scalar::u16: {
                uint16_t v;
                std::memcpy(&v, b, 2);
                return v;
            }
            case Scalar::i32: {
                int32_t v;
                std::memcpy(&v, b, 4);
                return v;
            }
            case Scalar::u32: {
                uint32_t v;
                std::memcpy(&v, b, 4);
                return v;
            }
            case Scalar::f32: {
                float v;
                std::memcpy(&v, b, 4);
                return v;
            }
            case Scalar::f64: {
                double v;
                std::memcpy(&v, b, 8);
                return v;
            }
        }
        return 0.0;
    }

    uint64_t list_count(const Property& p, const Element& e, uint64_t i) {
        const double n = value(p.count_type, e, i);
        if (!(n >= 0.0)) fail(where(e, i), "a list has a negative length");
        // Each entry takes at least one byte: a length past the end is caught before it is used.
        if (n > static_cast<double>(m_bytes.size() - m_pos)) {
            fail(where(e, i),
                 "a list of " + index_text(n) + " entries runs past the end of the file");
        }
        return static_cast<uint64_t>(n);
    }

    void skip_element(const Element& e, uint64_t i) {
        begin_element();
        for (const Property& p : e.properties) {
            const uint64_t n = p.is_list ? list_count(p, e, i) : 1;
            for (uint64_t k = 0; k < n; ++k)
                value(p.type, e, i);
        }
    }

    void read_vertices(const Element& e) {
        int axis_of[3] = {-1, -1, -1};
        for (size_t k = 0; k < e.properties.size(); ++k) {
            const Property& p = e.properties[k];
            for (int a = 0; a < 3; ++a) {
                if (p.name == std::string(1, "xyz"[a]) && !p.is_list)
                    axis_of[a] = static_cast<int>(k);
            }
        }
        for (int a = 0; a < 3; ++a) {
            if (axis_of[a] < 0) {
                fail("line " + std::to_string(e.header_line),
                     std::string("the vertex element has no '") + "xyz"[a] + "' property");
            }
        }
        m_mesh.positions.resize(e.count);
        for (uint64_t i = 0; i < e.count; ++i) {
            begin_element();
            Vec3 v(0.0);
            for (size_t k = 0; k < e.properties.size(); ++k) {
                const Property& p = e.properties[k];
                const uint64_t n = p.is_list ? list_count(p, e, i) : 1;
                for (uint64_t j = 0; j < n; ++j) {
                    const double x = value(p.type, e, i);
                    for (int a = 0; a < 3; ++a) {
                        if (axis_of[a] == static_cast<int>(k)) {
                            if (!std::isfinite(x)) {
                                fail(where(e, i), std::string("the coordinate ") + "xyz"[a] +
                                                      " is not a finite number");
                            }
                            v[a] = x;
                        }
                    }
                }
            }
            m_mesh.positions[i] = v;
        }
    }

    void read_faces(const Element& e, bool strips) {
        int list = -1;
        for (size_t k = 0; k < e.properties.size(); ++k) {
            const Property& p = e.properties[k];
            if (p.is_list && (p.name == "vertex_indices" || p.name == "vertex_index"))
                list = static_cast<int>(k);
        }
        if (list < 0) {
            fail("line " + std::to_string(e.header_line),
                 "the " + e.name + " element has no 'vertex_indices' list");
        }
        const uint32_t group = strips ? 1 : 0;
        std::vector<int64_t> ring;
        for (uint64_t i = 0; i < e.count; ++i) {
            begin_element();
            const uint64_t location = m_encoding == Encoding::ascii ? m_element_line : i + 1;
            for (size_t k = 0; k < e.properties.size(); ++k) {
                const Property& p = e.properties[k];
                const uint64_t n = p.is_list ? list_count(p, e, i) : 1;
                if (static_cast<int>(k) != list) {
                    for (uint64_t j = 0; j < n; ++j)
                        value(p.type, e, i);
                    continue;
                }
                if (!is_integer(p.type)) fail(where(e, i), "vertex indices must be integers");
                ring.clear();
                for (uint64_t j = 0; j < n; ++j) {
                    const double v = value(p.type, e, i);
                    const bool restart = strips && v == -1.0;
                    if (!restart && !(v >= 0.0 && v < static_cast<double>(m_vertex_count))) {
                        fail(where(e, i), "the vertex index " + index_text(v) +
                                              " is out of range (the file has " +
                                              std::to_string(m_vertex_count) + " vertices)");
                    }
                    ring.push_back(restart ? -1 : static_cast<int64_t>(v));
                }
                if (strips) {
                    add_strip(ring, group, location);
                } else {
                    if (n < 3) {
                        fail(where(e, i),
                             "a face needs at least 3 vertices, this one has " + std::to_string(n));
                    }
                    add_face(ring.data(), ring.size(), group, location);
                }
            }
        }
    }

    void add_face(const int64_t* v, size_t n, uint32_t group, uint64_t location) {
        MeshFace f;
        f.first = static_cast<uint32_t>(m_mesh.indices.size());
        f.count = static_cast<uint32_t>(n);
        f.group = group;
        f.location = location;
        for (size_t k = 0; k < n; ++k)
            m_mesh.indices.push_back(static_cast<uint32_t>(v[k]));
        m_mesh.faces.push_back(f);
    }

    // Triangle k of a strip is (k, k+1, k+2), every other one turned over so that all keep the
    // first's winding. Triangles that repeat a vertex only join runs: they are left out.
    void add_strip(const std::vector<int64_t>& strip, uint32_t group, uint64_t location) {
        size_t run = 0;
        for (size_t k = 0; k < strip.size(); ++k) {
            if (strip[k] < 0) {
                run = 0;
                continue;
            }
            if (++run < 3) continue;
            int64_t t[3] = {strip[k - 2], strip[k - 1], strip[k]};
            if ((run - 3) % 2 == 1) std::swap(t[0], t[1]);
            if (t[0] == t[1] || t[1] == t[2] || t[0] == t[2]) continue;
            add_face(t, 3, group, location);
        }
    }

    const std::string& m_bytes;
    std::string m_file;
    Encoding m_encoding = Encoding::ascii;
    std::vector<Element> m_elements;
    uint64_t m_vertex_count = 0;
    size_t m_pos = 0;
    uint64_t m_line = 0;
    uint64_t m_element_line = 0;
    size_t m_element_byte = 0;
    MeshData m_mesh;
};

}  // namespace

MeshData read_ply(const std::string& bytes, const std::filesystem::path& path) {
    return PlyReader(bytes, path.string()).read();
}

}  // namespace hcrt
