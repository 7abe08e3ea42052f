#include "core/mesh.h"

#include <algorithm>
#include <cstring>

#include "core/error.h"
#include "core/file_read.h"

namespace hcrt {
namespace {

std::string lower(std::string s) {
    std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return std::tolower(c); });
    return s;
}

bool starts_with(const std::string& bytes, std::string_view prefix) {
    return bytes.size() >= prefix.size() &&
           std::memcmp(bytes.data(), prefix.data(), prefix.size()) == 0;
}

// What a file's first bytes say it is, for messages about a mismatched extension; empty if
// they say nothing recognisable.
std::string sniff(const std::string& bytes) {
    if (starts_with(bytes, "ply\n") || starts_with(bytes, "ply\r\n")) return "a PLY mesh";
    if (starts_with(bytes, "glTF")) return "a binary glTF (.glb) mesh";
    if (starts_with(bytes, "\x89PNG")) return "a PNG image";
    if (starts_with(bytes, "\xff\xd8\xff")) return "a JPEG image";
    if (starts_with(bytes, "PK\x03\x04")) return "a ZIP archive";
    if (starts_with(bytes, "\x76\x2f\x31\x01")) return "an OpenEXR image";
    const size_t first = bytes.find_first_not_of(" \t\r\n");
    if (first != std::string::npos && bytes[first] == '{') return "JSON text";
    if (bytes.find('\0') < std::min<size_t>(bytes.size(), 4096)) return "binary data";
    return "";
}

}  // namespace

MeshFormat mesh_format_for(const std::filesystem::path& path) {
    const std::string ext = lower(path.extension().string());
    if (ext == ".obj") return MeshFormat::obj;
    if (ext == ".ply") return MeshFormat::ply;
    if (ext == ".stl") return MeshFormat::stl;
    if (ext == ".gltf" || ext == ".glb") return MeshFormat::gltf;
    throw InputError(path.string(), "",
                     "unknown mesh extension '" + path.extension().string() +
                         "' (use .obj, .ply, .stl, .gltf or .glb)");
}

std::string MeshData::describe(const MeshFace& face) const {
    const MeshFaceGroup& g = groups.at(face.group);
    if (g.kind == MeshLocation::line) return "line " + std::to_string(face.location);
    return g.label + " " + std::to_string(face.location);
}

MeshData read_mesh(const std::filesystem::path& path, bool materials_needed) {
    const MeshFormat format = mesh_format_for(path);
    const std::string bytes = read_input_file(path, "mesh file", kMaxMeshFileBytes);
    const std::string ext = lower(path.extension().string());
    const std::string seen = sniff(bytes);
    auto mismatch = [&](const char* expected) {
        throw InputError(path.string(), "",
                         "the file is " + seen + ", not " + expected + " as its extension says");
    };
    switch (format) {
        case MeshFormat::obj:
            if (!seen.empty()) mismatch("an OBJ mesh");
            return read_obj(bytes, path, materials_needed);
        case MeshFormat::ply:
            if (seen != "a PLY mesh") {
                if (seen.empty()) {
                    throw InputError(path.string(), "line 1",
                                     "not a PLY file: it does not begin with 'ply'");
                }
                mismatch("a PLY mesh");
            }
            return read_ply(bytes, path);
        case MeshFormat::stl:
            if (seen == "a PLY mesh" || seen == "a binary glTF (.glb) mesh" ||
                seen == "a PNG image" || seen == "a JPEG image" || seen == "JSON text" ||
                seen == "an OpenEXR image" || seen == "a ZIP archive") {
                mismatch("an STL mesh");
            }
            return read_stl(bytes, path);
        case MeshFormat::gltf:
            if (ext == ".glb" && seen != "a binary glTF (.glb) mesh") {
                if (seen.empty()) {
                    throw InputError(path.string(), "",
                                     "not a binary glTF file: it does not begin with 'glTF'");
                }
                mismatch("a binary glTF (.glb) mesh");
            }
            if (ext == ".gltf" && seen != "JSON text") {
                if (seen.empty()) {
                    throw InputError(path.string(), "",
                                     "not a glTF file: a .gltf file is JSON, beginning with '{'");
                }
                mismatch("a glTF (.gltf) JSON file");
            }
            return read_gltf(bytes, path);
    }
    return {};
}

}  // namespace hcrt
