#include "core/mesh/mesh.h"

#include <algorithm>
#include <cstring>

#include "core/error.h"
#include "core/file_read.h"

namespace hcrt {

MeshFormat mesh_format_for(const std::filesystem::path& path) {
    const std::string ext = lowercase_extension(path);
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
    const std::string ext = lowercase_extension(path);
    const std::string seen = describe_content(bytes);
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
