#pragma once
// Mesh files: OBJ/MTL, PLY (ASCII and binary: faces and triangle strips), STL (ASCII and
// binary) and glTF 2.0 (.gltf and .glb), read into one neutral form that the scene loader turns
// into scene polygons (see docs/scene-format.md, "Meshes").
//
// The extension picks the reader; an unknown extension, or content that does not match it
// (a PLY file named .obj, a PNG named .glb), is an InputError. So is every bad value: a
// coordinate that is not a finite number, an index past the end or overflowing, a face of
// fewer than 3 vertices, a count that the file's length cannot hold. Each names the file and
// the place: "line 12" in text formats, the element's index (and byte offset) in binary ones,
// the JSON path in glTF.
//
// Readers do not judge geometry: faces may be non-planar, self-intersecting or degenerate.
// The scene loader triangulates or skips them.

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "core/math.h"

namespace hcrt {

enum class MeshFormat { obj, ply, stl, gltf };

// The format for a file name, or an InputError naming the supported extensions.
MeshFormat mesh_format_for(const std::filesystem::path& path);

struct MeshMaterial {
    std::string name;
    Rgb diffuse{0.0};
    Rgb specular{0.0};
    double shininess = 0.0;  // Phong exponent (OBJ's Ns); 0 when the file gives none
    Rgb emission{0.0};
};

// How a face's `location` reads in messages.
enum class MeshLocation : uint8_t {
    line,     // "line 12" of a text file
    element,  // "<label> 7" (1-based), e.g. "face 7" of a binary PLY, "triangle 7" of an STL
};

// A run of faces that share how their places are named: one per file for OBJ, PLY and STL,
// one per primitive for glTF ("meshes[0].primitives[1]: triangle 7").
struct MeshFaceGroup {
    std::string label;  // "face", "triangle", "meshes[0].primitives[1]: triangle"
    MeshLocation kind = MeshLocation::line;
};

struct MeshFace {
    uint32_t first = 0;     // into MeshData::indices
    uint32_t count = 0;     // vertices of the face, >= 3
    int32_t material = -1;  // into MeshData::materials, -1 for none
    uint32_t group = 0;
    uint64_t location = 0;  // line number or 1-based element index
};

struct MeshData {
    std::vector<Vec3> positions;  // in the mesh's own frame, after any node transforms
    std::vector<uint32_t> indices;
    std::vector<MeshFace> faces;
    std::vector<MeshMaterial> materials;
    std::vector<MeshFaceGroup> groups;
    std::vector<std::string> warnings;  // one line each, without the file name

    std::string describe(const MeshFace& face) const;  // "line 12", "face 7", ...
};

// Reads a mesh file whole (a regular file of at most kMaxMeshFileBytes). Throws InputError.
// Without `materials_needed` (the scene gives the mesh a material) a missing MTL library is
// no error.
MeshData read_mesh(const std::filesystem::path& path, bool materials_needed = true);

// The readers behind read_mesh, on the file's bytes; `path` names the file in messages and
// locates the files it refers to (MTL libraries, glTF buffers).
MeshData read_obj(const std::string& bytes, const std::filesystem::path& path,
                  bool materials_needed = true);
MeshData read_ply(const std::string& bytes, const std::filesystem::path& path);
MeshData read_stl(const std::string& bytes, const std::filesystem::path& path);
MeshData read_gltf(const std::string& bytes, const std::filesystem::path& path);

}  // namespace hcrt
