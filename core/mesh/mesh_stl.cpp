// STL meshes, binary and ASCII. A file is binary when its length is exactly that of the
// triangle count in its header (84 + 50 n bytes), since binary files may also begin with
// "solid"; otherwise it must be ASCII ("solid ... facet ... outer loop ... vertex x y z ...").
// Every triangle is a face of its own; STL has no materials.

#include <charconv>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <limits>

#include "core/error.h"
#include "core/mesh/mesh.h"

namespace hcrt {
namespace {

class AsciiStl {
  public:
    AsciiStl(const std::string& bytes, std::string file)
        : m_bytes(bytes), m_file(std::move(file)) {}

    MeshData read() {
        m_mesh.groups.push_back({"facet", MeshLocation::line});
        if (word() != "solid")
            fail("not an STL file: it is not binary and does not begin with 'solid'");
        skip_rest_of_line();  // the solid's name
        for (;;) {
            const std::string_view w = word();
            if (w == "endsolid") break;
            if (w.empty()) fail("the file ends before 'endsolid'");
            if (w != "facet") fail("expected 'facet' or 'endsolid', not '" + std::string(w) + "'");
            read_facet();
        }
        if (m_mesh.faces.empty())
            throw InputError(m_file, "", "the mesh has no faces (no 'facet')");
        return std::move(m_mesh);
    }

  private:
    [[noreturn]] void fail(const std::string& what) const {
        throw InputError(m_file, "line " + std::to_string(m_line), what);
    }

    std::string_view word() {
        while (m_pos < m_bytes.size() && std::isspace(static_cast<unsigned char>(m_bytes[m_pos]))) {
            if (m_bytes[m_pos] == '\n') ++m_line;
            ++m_pos;
        }
        const size_t start = m_pos;
        while (m_pos < m_bytes.size() && !std::isspace(static_cast<unsigned char>(m_bytes[m_pos])))
            ++m_pos;
        return std::string_view(m_bytes).substr(start, m_pos - start);
    }

    void skip_rest_of_line() {
        while (m_pos < m_bytes.size() && m_bytes[m_pos] != '\n')
            ++m_pos;
    }

    void expect(std::string_view w) {
        const std::string_view got = word();
        if (got != w) {
            fail("expected '" + std::string(w) + "', not '" +
                 (got.empty() ? std::string("the end of the file") : std::string(got)) + "'");
        }
    }

    double number() {
        const std::string_view w = word();
        const char* first = w.data();
        const char* last = w.data() + w.size();
        if (first != last && *first == '+') ++first;
        double v = 0.0;
        const auto [ptr, ec] = std::from_chars(first, last, v);
        if (w.empty() || (ec != std::errc() && ec != std::errc::result_out_of_range) ||
            ptr != last) {
            fail("'" + std::string(w) + "' is not a number");
        }
        // Out of range: strtod tells overflow (infinite) from underflow (zero).
        if (ec == std::errc::result_out_of_range) v = std::strtod(std::string(w).c_str(), nullptr);
        if (!std::isfinite(v)) {
            fail("the coordinate '" + std::string(w) + "' is not a finite number");
        }
        return v;
    }

    void read_facet() {
        const uint64_t line = m_line;
        expect("normal");
        for (int k = 0; k < 3; ++k) {
            // A normal may be written as NaN by some exporters; it is not used.
            word();
        }
        expect("outer");
        expect("loop");
        MeshFace f;
        f.first = static_cast<uint32_t>(m_mesh.indices.size());
        f.location = line;
        for (;;) {
            const std::string_view w = word();
            if (w == "endloop") break;
            if (w != "vertex") fail("expected 'vertex' or 'endloop', not '" + std::string(w) + "'");
            Vec3 v;
            for (int a = 0; a < 3; ++a)
                v[a] = number();
            m_mesh.indices.push_back(static_cast<uint32_t>(m_mesh.positions.size()));
            m_mesh.positions.push_back(v);
            ++f.count;
        }
        if (f.count < 3) {
            throw InputError(
                m_file, "line " + std::to_string(line),
                "a facet needs at least 3 vertices, this one has " + std::to_string(f.count));
        }
        expect("endfacet");
        m_mesh.faces.push_back(f);
    }

    const std::string& m_bytes;
    std::string m_file;
    size_t m_pos = 0;
    uint64_t m_line = 1;
    MeshData m_mesh;
};

MeshData read_binary_stl(const std::string& bytes, const std::string& file, uint32_t count) {
    MeshData mesh;
    mesh.groups.push_back({"triangle", MeshLocation::element});
    mesh.positions.resize(size_t{count} * 3);
    mesh.indices.resize(size_t{count} * 3);
    mesh.faces.resize(count);
    for (uint32_t t = 0; t < count; ++t) {
        const char* p = bytes.data() + 84 + size_t{t} * 50 + 12;  // past the normal
        for (int k = 0; k < 3; ++k) {
            float xyz[3];
            std::memcpy(xyz, p + 12 * k, 12);  // little-endian, as the format requires
            for (int a = 0; a < 3; ++a) {
                if (!std::isfinite(xyz[a])) {
                    throw InputError(file, "triangle " + std::to_string(t + 1),
                                     std::string("vertex ") + std::to_string(k + 1) +
                                         " has a coordinate that is not a finite number");
                }
            }
            mesh.positions[size_t{t} * 3 + k] = Vec3(xyz[0], xyz[1], xyz[2]);
            mesh.indices[size_t{t} * 3 + k] = t * 3 + k;
        }
        mesh.faces[t] = MeshFace{t * 3, 3, -1, 0, uint64_t{t} + 1};
    }
    if (count == 0)
        throw InputError(file, "", "the mesh has no faces (its header counts 0 triangles)");
    return mesh;
}

}  // namespace

MeshData read_stl(const std::string& bytes, const std::filesystem::path& path) {
    const std::string file = path.string();
    if (bytes.size() >= 84) {
        uint32_t count;
        std::memcpy(&count, bytes.data() + 80, 4);
        if (bytes.size() == 84 + uint64_t{count} * 50) return read_binary_stl(bytes, file, count);
        const size_t first = bytes.find_first_not_of(" \t\r\n");
        if (first == std::string::npos || bytes.compare(first, 5, "solid") != 0) {
            throw InputError(file, "",
                             "a binary STL of " + std::to_string(count) + " triangles is " +
                                 std::to_string(84 + uint64_t{count} * 50) +
                                 " bytes, but this file has " + std::to_string(bytes.size()) +
                                 " (it is cut short or not an STL file)");
        }
    }
    return AsciiStl(bytes, file).read();
}

}  // namespace hcrt
