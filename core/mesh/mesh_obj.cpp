// OBJ/MTL meshes: tinyobjloader parses; a scan of our own first checks what tinyobjloader
// lets through (non-finite coordinates, indices past the end or overflowing, faces of fewer
// than 3 vertices) and gives each face its line number.

#include <charconv>
#include <cmath>
#include <cstdlib>
#include <sstream>

#include <tiny_obj_loader.h>

#include "core/error.h"
#include "core/file_read.h"
#include "core/mesh/mesh.h"

namespace hcrt {
namespace {

std::string_view trim(std::string_view s) {
    const size_t a = s.find_first_not_of(" \t\r");
    if (a == std::string_view::npos) return {};
    const size_t b = s.find_last_not_of(" \t\r");
    return s.substr(a, b - a + 1);
}

struct FaceRef {
    int64_t index;  // as written: 1-based, or negative (relative)
    uint64_t line;
    int64_t vertices_before;  // vertices defined above this line
};

// The next whitespace-separated word of `s` from `pos` on (empty at the end).
std::string_view next_word(std::string_view s, size_t& pos) {
    while (pos < s.size() && (s[pos] == ' ' || s[pos] == '\t' || s[pos] == '\r'))
        ++pos;
    const size_t start = pos;
    while (pos < s.size() && s[pos] != ' ' && s[pos] != '\t' && s[pos] != '\r')
        ++pos;
    return s.substr(start, pos - start);
}

// Checks every `v` and `f` statement; returns the line number of each face, in file order.
std::vector<uint64_t> scan_obj(const std::string& text, const std::string& file) {
    std::vector<uint64_t> face_lines;
    std::vector<FaceRef> refs;
    int64_t vertices = 0;
    uint64_t line = 0;
    size_t pos = 0;
    auto fail = [&](const std::string& what) {
        throw InputError(file, "line " + std::to_string(line), what);
    };
    while (pos <= text.size()) {
        size_t end = text.find('\n', pos);
        if (end == std::string::npos) end = text.size();
        ++line;
        const std::string_view s = trim(std::string_view(text).substr(pos, end - pos));
        pos = end + 1;
        if (s.size() >= 2 && (s[1] == ' ' || s[1] == '\t') && s[0] == 'v') {
            size_t at = 1;
            for (int c = 0; c < 3; ++c) {
                const std::string_view word = next_word(s, at);
                if (word.empty()) {
                    fail("a vertex needs 3 coordinates, this one has " + std::to_string(c));
                }
                const char* first = word.data() + (word[0] == '+' ? 1 : 0);
                double v = 0.0;
                const auto [ptr, ec] = std::from_chars(first, word.data() + word.size(), v);
                const bool number = ptr == word.data() + word.size() &&
                                    (ec == std::errc() || ec == std::errc::result_out_of_range);
                if (!number) fail("the coordinate '" + std::string(word) + "' is not a number");
                // Out of range: strtod tells overflow (infinite) from underflow (zero).
                if (ec == std::errc::result_out_of_range)
                    v = std::strtod(std::string(word).c_str(), nullptr);
                if (!std::isfinite(v)) {
                    fail("the coordinate '" + std::string(word) + "' is not a finite number");
                }
            }
            ++vertices;
        } else if (s.size() >= 2 && (s[1] == ' ' || s[1] == '\t') && s[0] == 'f') {
            size_t at = 1, count = 0;
            for (std::string_view word = next_word(s, at); !word.empty();
                 word = next_word(s, at), ++count) {
                const std::string_view index_text = word.substr(0, word.find('/'));
                int64_t index = 0;
                const auto [ptr, ec] = std::from_chars(
                    index_text.data(), index_text.data() + index_text.size(), index);
                if (ec == std::errc::result_out_of_range) {
                    fail("the vertex index " + std::string(index_text) + " is out of range");
                }
                if (ec != std::errc() || ptr != index_text.data() + index_text.size() ||
                    index == 0) {
                    fail("'" + std::string(word) +
                         "' is not a vertex reference (a non-zero index, optionally followed by "
                         "/texture/normal)");
                }
                refs.push_back({index, line, vertices});
            }
            if (count < 3) {
                fail("a face needs at least 3 vertices, this one has " + std::to_string(count));
            }
            face_lines.push_back(line);
        }
        if (end == text.size()) break;
    }
    // Forward references are allowed: positive indices are checked against the whole file.
    for (const FaceRef& r : refs) {
        const int64_t resolved = r.index > 0 ? r.index : r.vertices_before + r.index + 1;
        if (resolved < 1 || resolved > vertices) {
            throw InputError(file, "line " + std::to_string(r.line),
                             "the vertex index " + std::to_string(r.index) +
                                 " is out of range (the file has " + std::to_string(vertices) +
                                 " vertices)");
        }
    }
    return face_lines;
}

// MTL libraries through the same checked read as every input file.
class CheckedMaterialReader : public tinyobj::MaterialReader {
  public:
    CheckedMaterialReader(std::filesystem::path folder, bool required)
        : m_folder(std::move(folder)), m_required(required) {}

    bool operator()(const std::string& name, std::vector<tinyobj::material_t>* materials,
                    std::map<std::string, int>* names, std::string* warn,
                    std::string* err) override {
        const std::filesystem::path path = m_folder / name;
        std::error_code ec;
        if (!m_required && !std::filesystem::exists(path, ec)) return true;
        std::istringstream in(read_input_file(path, "MTL file", kMaxTextFileBytes));
        tinyobj::LoadMtl(names, materials, &in, warn, err);
        return true;
    }

  private:
    std::filesystem::path m_folder;
    bool m_required;
};

std::string without_trailing_newlines(std::string s) {
    while (!s.empty() && (s.back() == '\n' || s.back() == '\r'))
        s.pop_back();
    return s;
}

}  // namespace

MeshData read_obj(const std::string& bytes, const std::filesystem::path& path,
                  bool materials_needed) {
    const std::string file = path.string();
    const std::vector<uint64_t> face_lines = scan_obj(bytes, file);

    tinyobj::attrib_t attrib;
    std::vector<tinyobj::shape_t> shapes;
    std::vector<tinyobj::material_t> materials;
    std::string warn, err;
    std::istringstream in(bytes);
    CheckedMaterialReader mtl(path.parent_path(), materials_needed);
    if (!tinyobj::LoadObj(&attrib, &shapes, &materials, &warn, &err, &in, &mtl,
                          /*triangulate=*/false)) {
        throw InputError(file, "", "cannot parse the OBJ file: " + without_trailing_newlines(err));
    }

    MeshData mesh;
    mesh.groups.push_back({"face", MeshLocation::line});
    for (const tinyobj::material_t& mt : materials) {
        MeshMaterial m;
        m.name = mt.name;
        m.diffuse = Rgb(mt.diffuse[0], mt.diffuse[1], mt.diffuse[2]);
        m.specular = Rgb(mt.specular[0], mt.specular[1], mt.specular[2]);
        m.shininess = mt.shininess;
        m.emission = Rgb(mt.emission[0], mt.emission[1], mt.emission[2]);
        mesh.materials.push_back(m);
    }
    const size_t vertex_count = attrib.vertices.size() / 3;
    mesh.positions.resize(vertex_count);
    for (size_t i = 0; i < vertex_count; ++i) {
        mesh.positions[i] =
            Vec3(attrib.vertices[3 * i], attrib.vertices[3 * i + 1], attrib.vertices[3 * i + 2]);
    }
    size_t total_faces = 0;
    for (const auto& shape : shapes)
        total_faces += shape.mesh.num_face_vertices.size();
    // Faces take their scanned line numbers while tinyobjloader kept every face in order.
    const bool lines_match = total_faces == face_lines.size();
    if (!lines_match) mesh.groups[0] = {"face", MeshLocation::element};
    uint64_t face_number = 0;
    for (const auto& shape : shapes) {
        size_t offset = 0;
        for (size_t f = 0; f < shape.mesh.num_face_vertices.size(); ++f, ++face_number) {
            const uint32_t n = shape.mesh.num_face_vertices[f];
            MeshFace face;
            face.first = static_cast<uint32_t>(mesh.indices.size());
            face.count = n;
            face.location = lines_match ? face_lines[face_number] : face_number + 1;
            const int mi = shape.mesh.material_ids.empty() ? -1 : shape.mesh.material_ids[f];
            face.material = (mi >= 0 && static_cast<size_t>(mi) < materials.size()) ? mi : -1;
            for (uint32_t k = 0; k < n; ++k) {
                const int vi = shape.mesh.indices[offset + k].vertex_index;
                if (vi < 0 || static_cast<size_t>(vi) >= vertex_count) {
                    throw InputError(file, mesh.describe(face),
                                     "the face refers to a vertex that does not exist");
                }
                mesh.indices.push_back(static_cast<uint32_t>(vi));
            }
            offset += n;
            mesh.faces.push_back(face);
        }
    }
    if (mesh.faces.empty()) throw InputError(file, "", "the mesh has no faces ('f' lines)");
    return mesh;
}

}  // namespace hcrt
