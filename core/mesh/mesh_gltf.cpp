// glTF 2.0 meshes (.gltf JSON with its buffers, or .glb), parsed by tinygltf. hcrt reads what
// shapes light: the triangles of every mesh instance in the default scene, placed by the node
// transforms; a material's base colour as the diffuse reflectance and its emissive factor
// (times KHR_materials_emissive_strength) as emission. Textures are not read. Buffers are
// read through the same checked file read as every input, and every accessor is checked
// against its buffer before it is read.

#include <cmath>
#include <cstring>

#include <tiny_gltf.h>
#include <glm/gtc/quaternion.hpp>

#include "core/error.h"
#include "core/file_read.h"
#include "core/mesh/mesh.h"

namespace hcrt {
namespace {

// Node graphs must be trees; a deeper one is a cycle or an attack, not a model.
constexpr int kMaxNodeDepth = 256;

bool read_buffer_file(std::vector<unsigned char>* out, std::string* err, const std::string& path,
                      void*) {
    try {
        const std::string bytes = read_input_file(path, "glTF buffer", kMaxMeshFileBytes);
        out->assign(bytes.begin(), bytes.end());
        return true;
    } catch (const InputError& e) {
        *err = e.what();
        return false;
    }
}
bool file_exists(const std::string& path, void*) {
    std::error_code ec;
    return std::filesystem::exists(path, ec);
}
std::string expand_path(const std::string& path, void*) {
    return path;
}
bool refuse_write(std::string* err, const std::string&, const std::vector<unsigned char>&, void*) {
    *err = "hcrt does not write glTF files";
    return false;
}
// Images are not decoded: hcrt uses no textures.
bool skip_image(tinygltf::Image*, const int, std::string*, std::string*, int, int,
                const unsigned char*, int, void*) {
    return true;
}

class GltfMesh {
  public:
    GltfMesh(const tinygltf::Model& model, std::string file)
        : m_model(model), m_file(std::move(file)) {}

    MeshData convert() {
        for (size_t i = 0; i < m_model.materials.size(); ++i)
            m_mesh.materials.push_back(material(i));
        std::vector<int> roots;
        if (!m_model.scenes.empty()) {
            const int s = m_model.defaultScene >= 0 ? m_model.defaultScene : 0;
            if (static_cast<size_t>(s) >= m_model.scenes.size())
                fail("scene", "the default scene does not exist");
            roots = m_model.scenes[s].nodes;
        } else {
            // No scene: every mesh once, in place (the spec leaves such files to the reader).
            for (size_t m = 0; m < m_model.meshes.size(); ++m)
                add_mesh(static_cast<int>(m), Mat4(1.0));
        }
        for (int n : roots)
            add_node(n, Mat4(1.0), 0);
        if (m_mesh.faces.empty())
            fail("", "the mesh has no triangles (no mesh in the scene draws any)");
        return std::move(m_mesh);
    }

  private:
    [[noreturn]] void fail(const std::string& where, const std::string& what) const {
        throw InputError(m_file, where, what);
    }

    MeshMaterial material(size_t i) const {
        const tinygltf::Material& gm = m_model.materials[i];
        MeshMaterial m;
        m.name = gm.name.empty() ? "materials[" + std::to_string(i) + "]" : gm.name;
        const std::vector<double>& c = gm.pbrMetallicRoughness.baseColorFactor;
        if (c.size() >= 3) m.diffuse = Rgb(c[0], c[1], c[2]);
        double strength = 1.0;
        auto ext = gm.extensions.find("KHR_materials_emissive_strength");
        if (ext != gm.extensions.end() && ext->second.Has("emissiveStrength") &&
            ext->second.Get("emissiveStrength").IsNumber()) {
            strength = ext->second.Get("emissiveStrength").GetNumberAsDouble();
        }
        if (gm.emissiveFactor.size() >= 3) {
            m.emission =
                strength * Rgb(gm.emissiveFactor[0], gm.emissiveFactor[1], gm.emissiveFactor[2]);
        }
        const std::string where = "materials[" + std::to_string(i) + "]";
        if (!is_finite(m.diffuse) || !is_finite(m.emission)) fail(where, "a colour is not finite");
        return m;
    }

    // The spec's default material (white, not emitting), for primitives that name none.
    int default_material() {
        if (m_default_material < 0) {
            MeshMaterial m;
            m.name = "default";
            m.diffuse = Rgb(1.0);
            m_default_material = static_cast<int>(m_mesh.materials.size());
            m_mesh.materials.push_back(m);
        }
        return m_default_material;
    }

    static Mat4 node_matrix(const tinygltf::Node& node) {
        Mat4 m(1.0);
        if (node.matrix.size() == 16) {
            for (int c = 0; c < 4; ++c)
                for (int r = 0; r < 4; ++r)
                    m[c][r] = node.matrix[4 * c + r];
            return m;
        }
        Mat4 t(1.0), r(1.0), s(1.0);
        if (node.translation.size() == 3)
            t[3] = Vec4(node.translation[0], node.translation[1], node.translation[2], 1.0);
        if (node.rotation.size() == 4) {
            const glm::dquat q(node.rotation[3], node.rotation[0], node.rotation[1],
                               node.rotation[2]);
            r = glm::mat4_cast(glm::normalize(q));
        }
        if (node.scale.size() == 3) {
            s[0][0] = node.scale[0];
            s[1][1] = node.scale[1];
            s[2][2] = node.scale[2];
        }
        return t * r * s;
    }

    void add_node(int n, const Mat4& parent, int depth) {
        const std::string where = "nodes[" + std::to_string(n) + "]";
        if (n < 0 || static_cast<size_t>(n) >= m_model.nodes.size())
            fail(where, "the node does not exist");
        if (depth > kMaxNodeDepth)
            fail(where, "the node hierarchy is deeper than " + std::to_string(kMaxNodeDepth) +
                            " levels (a cycle?)");
        const tinygltf::Node& node = m_model.nodes[n];
        const Mat4 m = parent * node_matrix(node);
        for (int r = 0; r < 4; ++r)
            for (int c = 0; c < 4; ++c)
                if (!std::isfinite(m[c][r])) fail(where, "the node's transform is not finite");
        if (node.mesh >= 0) add_mesh(node.mesh, m);
        for (int child : node.children)
            add_node(child, m, depth + 1);
    }

    // The bytes of accessor `a`, checked: element k starts at base + k * stride.
    struct View {
        const unsigned char* base = nullptr;
        size_t stride = 0;
        size_t count = 0;
        int component = 0;
    };
    View view(int a, const std::string& where, int want_type) const {
        const std::string at = "accessors[" + std::to_string(a) + "]";
        if (a < 0 || static_cast<size_t>(a) >= m_model.accessors.size())
            fail(where, "refers to " + at + ", which does not exist");
        const tinygltf::Accessor& acc = m_model.accessors[a];
        if (acc.sparse.isSparse) fail(at, "sparse accessors are not supported");
        if (acc.type != want_type)
            fail(at, want_type == TINYGLTF_TYPE_VEC3 ? "positions must be VEC3"
                                                     : "indices must be SCALAR");
        if (acc.bufferView < 0 ||
            static_cast<size_t>(acc.bufferView) >= m_model.bufferViews.size()) {
            fail(at, "the accessor has no buffer view");
        }
        const tinygltf::BufferView& bv = m_model.bufferViews[acc.bufferView];
        if (bv.buffer < 0 || static_cast<size_t>(bv.buffer) >= m_model.buffers.size())
            fail(at, "the buffer view's buffer does not exist");
        const std::vector<unsigned char>& data = m_model.buffers[bv.buffer].data;
        const int component =
            tinygltf::GetComponentSizeInBytes(static_cast<uint32_t>(acc.componentType));
        const int components = tinygltf::GetNumComponentsInType(static_cast<uint32_t>(acc.type));
        if (component <= 0 || components <= 0) fail(at, "unknown component type");
        const size_t element = static_cast<size_t>(component) * components;
        const size_t stride = bv.byteStride ? bv.byteStride : element;
        View v{nullptr, stride, acc.count, acc.componentType};
        if (acc.count == 0) return v;
        const uint64_t start = uint64_t{bv.byteOffset} + acc.byteOffset;
        const uint64_t end = start + (uint64_t{acc.count} - 1) * stride + element;
        if (bv.byteOffset > data.size() || bv.byteLength > data.size() - bv.byteOffset ||
            end > uint64_t{bv.byteOffset} + bv.byteLength || stride < element ||
            acc.count > data.size()) {
            fail(at, "the accessor runs past the end of its buffer");
        }
        v.base = data.data() + start;
        return v;
    }

    void add_mesh(int m, const Mat4& transform) {
        const std::string mesh_at = "meshes[" + std::to_string(m) + "]";
        if (m < 0 || static_cast<size_t>(m) >= m_model.meshes.size())
            fail(mesh_at, "the mesh does not exist");
        const bool mirrored = glm::determinant(Mat3(transform)) < 0.0;
        for (size_t p = 0; p < m_model.meshes[m].primitives.size(); ++p) {
            const tinygltf::Primitive& prim = m_model.meshes[m].primitives[p];
            const std::string at = mesh_at + ".primitives[" + std::to_string(p) + "]";
            if (prim.mode != TINYGLTF_MODE_TRIANGLES && prim.mode != TINYGLTF_MODE_TRIANGLE_STRIP &&
                prim.mode != TINYGLTF_MODE_TRIANGLE_FAN) {
                m_mesh.warnings.push_back(at + ": points and lines are not drawn");
                continue;
            }
            auto pos = prim.attributes.find("POSITION");
            if (pos == prim.attributes.end()) fail(at, "the primitive has no POSITION attribute");
            const View vp = view(pos->second, at, TINYGLTF_TYPE_VEC3);
            if (vp.component != TINYGLTF_COMPONENT_TYPE_FLOAT) fail(at, "POSITION must be floats");
            const uint32_t base = static_cast<uint32_t>(m_mesh.positions.size());
            for (size_t k = 0; k < vp.count; ++k) {
                float xyz[3];
                std::memcpy(xyz, vp.base + k * vp.stride, 12);
                if (!std::isfinite(xyz[0]) || !std::isfinite(xyz[1]) || !std::isfinite(xyz[2])) {
                    fail("accessors[" + std::to_string(pos->second) + "]",
                         "vertex " + std::to_string(k) +
                             " has a coordinate that is not a finite number");
                }
                m_mesh.positions.push_back(Vec3(transform * Vec4(xyz[0], xyz[1], xyz[2], 1.0)));
            }
            std::vector<uint32_t> index;
            if (prim.indices >= 0) {
                const View vi = view(prim.indices, at, TINYGLTF_TYPE_SCALAR);
                index.resize(vi.count);
                for (size_t k = 0; k < vi.count; ++k) {
                    const unsigned char* q = vi.base + k * vi.stride;
                    uint32_t v = 0;
                    if (vi.component == TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE)
                        v = q[0];
                    else if (vi.component == TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT) {
                        uint16_t s;
                        std::memcpy(&s, q, 2);
                        v = s;
                    } else if (vi.component == TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT)
                        std::memcpy(&v, q, 4);
                    else
                        fail("accessors[" + std::to_string(prim.indices) + "]",
                             "indices must be unsigned integers");
                    if (v >= vp.count) {
                        fail("accessors[" + std::to_string(prim.indices) + "]",
                             "index " + std::to_string(k) + " is " + std::to_string(v) +
                                 ", past the primitive's " + std::to_string(vp.count) +
                                 " vertices");
                    }
                    index[k] = v;
                }
            } else {
                index.resize(vp.count);
                for (size_t k = 0; k < vp.count; ++k)
                    index[k] = static_cast<uint32_t>(k);
            }
            const uint32_t group = static_cast<uint32_t>(m_mesh.groups.size());
            m_mesh.groups.push_back({at + ": triangle", MeshLocation::element});
            const int material =
                prim.material >= 0 && static_cast<size_t>(prim.material) < m_model.materials.size()
                    ? prim.material
                    : default_material();
            uint64_t triangle = 0;
            auto add = [&](uint32_t a, uint32_t b, uint32_t c) {
                ++triangle;
                if (a == b || b == c || a == c) return;  // strip and fan joins
                if (mirrored) std::swap(a, b);
                MeshFace f;
                f.first = static_cast<uint32_t>(m_mesh.indices.size());
                f.count = 3;
                f.material = material;
                f.group = group;
                f.location = triangle;
                for (uint32_t v : {a, b, c})
                    m_mesh.indices.push_back(base + v);
                m_mesh.faces.push_back(f);
            };
            const size_t n = index.size();
            if (prim.mode == TINYGLTF_MODE_TRIANGLES) {
                for (size_t k = 0; k + 2 < n; k += 3)
                    add(index[k], index[k + 1], index[k + 2]);
            } else if (prim.mode == TINYGLTF_MODE_TRIANGLE_STRIP) {
                for (size_t k = 0; k + 2 < n; ++k) {
                    if (k % 2 == 0)
                        add(index[k], index[k + 1], index[k + 2]);
                    else
                        add(index[k + 1], index[k], index[k + 2]);
                }
            } else {
                for (size_t k = 1; k + 1 < n; ++k)
                    add(index[0], index[k], index[k + 1]);
            }
        }
    }

    const tinygltf::Model& m_model;
    std::string m_file;
    MeshData m_mesh;
    int m_default_material = -1;
};

}  // namespace

MeshData read_gltf(const std::string& bytes, const std::filesystem::path& path) {
    const std::string file = path.string();
    tinygltf::TinyGLTF loader;
    loader.SetFsCallbacks({&file_exists, &expand_path, &read_buffer_file, &refuse_write, nullptr});
    loader.SetImageLoader(&skip_image, nullptr);
    tinygltf::Model model;
    std::string err, warn;
    const std::string base = path.parent_path().string();
    const bool binary = bytes.size() >= 4 && std::memcmp(bytes.data(), "glTF", 4) == 0;
    const bool ok =
        binary ? loader.LoadBinaryFromMemory(&model, &err, &warn,
                                             reinterpret_cast<const unsigned char*>(bytes.data()),
                                             static_cast<unsigned int>(bytes.size()), base)
               : loader.LoadASCIIFromString(&model, &err, &warn, bytes.data(),
                                            static_cast<unsigned int>(bytes.size()), base);
    if (!ok) {
        while (!err.empty() && (err.back() == '\n' || err.back() == '\r'))
            err.pop_back();
        for (char& c : err)
            if (c == '\n') c = ' ';
        throw InputError(file, "", "cannot parse the glTF file: " + err);
    }
    return GltfMesh(model, file).convert();
}

}  // namespace hcrt
