// Mesh loading: hcrt's readers (core/mesh/mesh.h) against assimp on the same bytes, in the same
// process, for each format, on the gallery's scan-sized mesh (scenes/meshes/rock.ply, 128,880
// triangles) written out in each format. Before the timings it prints which bad files each
// reader refuses, the other half of the choice of reader (docs/benchmarks.md, "Mesh loading").
//
// Both read from memory: hcrt's read_obj/read_ply/read_stl/read_gltf on the file's bytes,
// assimp's ReadFileFromMemory with no post-processing (the cheapest it can be asked to do).

#include <benchmark/benchmark.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <nlohmann/json.hpp>

#include "core/error.h"
#include "core/mesh/mesh.h"
#include "ratio_reporter.h"

#ifdef HCRT_HAVE_ASSIMP
#include <assimp/postprocess.h>
#include <assimp/scene.h>
#include <assimp/Importer.hpp>
#endif

namespace {

using namespace hcrt;
namespace fs = std::filesystem;

const MeshData& rock() {
    static const MeshData mesh = read_mesh(fs::path(HCRT_SOURCE_DIR) / "scenes/meshes/rock.ply");
    return mesh;
}

template <typename T>
void put(std::string& out, T v) {
    out.append(reinterpret_cast<const char*>(&v), sizeof v);
}

std::string as_obj(const MeshData& m) {
    std::ostringstream s;
    s.precision(9);
    for (const Vec3& v : m.positions)
        s << "v " << float(v.x) << ' ' << float(v.y) << ' ' << float(v.z) << '\n';
    for (const MeshFace& f : m.faces) {
        s << 'f';
        for (uint32_t k = 0; k < f.count; ++k)
            s << ' ' << m.indices[f.first + k] + 1;
        s << '\n';
    }
    return s.str();
}

std::string as_ply(const MeshData& m, bool binary) {
    std::ostringstream h;
    h << "ply\nformat " << (binary ? "binary_little_endian" : "ascii") << " 1.0\nelement vertex "
      << m.positions.size() << "\nproperty float x\nproperty float y\nproperty float z\n"
      << "element face " << m.faces.size() << "\nproperty list uchar int vertex_indices\n"
      << "end_header\n";
    std::string out = h.str();
    if (binary) {
        for (const Vec3& v : m.positions)
            for (int a = 0; a < 3; ++a)
                put(out, float(v[a]));
        for (const MeshFace& f : m.faces) {
            put(out, uint8_t(f.count));
            for (uint32_t k = 0; k < f.count; ++k)
                put(out, int32_t(m.indices[f.first + k]));
        }
        return out;
    }
    std::ostringstream s;
    s.precision(9);
    for (const Vec3& v : m.positions)
        s << float(v.x) << ' ' << float(v.y) << ' ' << float(v.z) << '\n';
    for (const MeshFace& f : m.faces) {
        s << f.count;
        for (uint32_t k = 0; k < f.count; ++k)
            s << ' ' << m.indices[f.first + k];
        s << '\n';
    }
    return out + s.str();
}

std::string as_stl(const MeshData& m) {
    std::string out(80, ' ');
    put(out, uint32_t(m.faces.size()));
    for (const MeshFace& f : m.faces) {
        for (int k = 0; k < 3; ++k)
            put(out, 0.0f);
        for (uint32_t k = 0; k < 3; ++k)
            for (int a = 0; a < 3; ++a)
                put(out, float(m.positions[m.indices[f.first + k]][a]));
        put(out, uint16_t(0));
    }
    return out;
}

std::string as_glb(const MeshData& m) {
    std::string bin;
    for (const Vec3& v : m.positions)
        for (int a = 0; a < 3; ++a)
            put(bin, float(v[a]));
    const size_t positions = bin.size();
    for (const MeshFace& f : m.faces)
        for (uint32_t k = 0; k < 3; ++k)
            put(bin, uint32_t(m.indices[f.first + k]));
    const nlohmann::json doc = {
        {"asset", {{"version", "2.0"}}},
        {"scene", 0},
        {"scenes", {{{"nodes", {0}}}}},
        {"nodes", {{{"mesh", 0}}}},
        {"meshes", {{{"primitives", {{{"attributes", {{"POSITION", 0}}}, {"indices", 1}}}}}}},
        {"accessors",
         {{{"bufferView", 0},
           {"componentType", 5126},
           {"count", m.positions.size()},
           {"type", "VEC3"}},
          {{"bufferView", 1},
           {"componentType", 5125},
           {"count", 3 * m.faces.size()},
           {"type", "SCALAR"}}}},
        {"bufferViews",
         {{{"buffer", 0}, {"byteOffset", 0}, {"byteLength", positions}},
          {{"buffer", 0}, {"byteOffset", positions}, {"byteLength", bin.size() - positions}}}},
        {"buffers", {{{"byteLength", bin.size()}}}}};
    std::string json = doc.dump();
    json.append((4 - json.size() % 4) % 4, ' ');
    bin.append((4 - bin.size() % 4) % 4, '\0');
    std::string out = "glTF";
    put(out, uint32_t(2));
    put(out, uint32_t(12 + 8 + json.size() + 8 + bin.size()));
    put(out, uint32_t(json.size()));
    out += "JSON" + json;
    put(out, uint32_t(bin.size()));
    out.append("BIN\0", 4);
    return out + bin;
}

struct Format {
    const char* name;
    const char* ext;
    std::string (*write)(const MeshData&);
    MeshData (*read)(const std::string&, const fs::path&);
};

MeshData read_obj_plain(const std::string& b, const fs::path& p) {
    return read_obj(b, p, false);
}

const Format kFormats[] = {
    {"obj", "obj", &as_obj, &read_obj_plain},
    {"ply_ascii", "ply", [](const MeshData& m) { return as_ply(m, false); }, &read_ply},
    {"ply_binary", "ply", [](const MeshData& m) { return as_ply(m, true); }, &read_ply},
    {"stl_binary", "stl", &as_stl, &read_stl},
    {"glb", "glb", &as_glb, &read_gltf},
};

const std::string& bytes_of(const Format& f) {
    static std::map<std::string, std::string> cache;
    auto it = cache.find(f.name);
    if (it == cache.end()) it = cache.emplace(f.name, f.write(rock())).first;
    return it->second;
}

void BM_hcrt(benchmark::State& state, const Format* f) {
    const std::string& bytes = bytes_of(*f);
    size_t faces = 0;
    for (auto _ : state) {
        const MeshData m = f->read(bytes, std::string("rock.") + f->ext);
        faces = m.faces.size();
        benchmark::DoNotOptimize(faces);
    }
    state.counters["faces"] = double(faces);
    state.counters["MB"] = bytes.size() / 1e6;
}

#ifdef HCRT_HAVE_ASSIMP
void BM_assimp(benchmark::State& state, const Format* f) {
    const std::string& bytes = bytes_of(*f);
    size_t faces = 0;
    for (auto _ : state) {
        Assimp::Importer importer;
        const aiScene* s = importer.ReadFileFromMemory(bytes.data(), bytes.size(), 0, f->ext);
        if (!s) {
            state.SkipWithError(importer.GetErrorString());
            break;
        }
        faces = 0;
        for (unsigned i = 0; i < s->mNumMeshes; ++i)
            faces += s->mMeshes[i]->mNumFaces;
        benchmark::DoNotOptimize(faces);
    }
    state.counters["faces"] = double(faces);
}

// Bad files: does each reader refuse them? (assimp: a null scene, or post-validation error.)
void robustness_table() {
    struct Bad {
        const char* what;
        const char* ext;
        std::string bytes;
    };
    const std::string tri = "v 0 0 0\nv 1 0 0\nv 0 1 0\n";
    const std::string ply =
        "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
        "property float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n";
    std::string cut_stl = as_stl(rock());
    cut_stl.resize(cut_stl.size() - 30);
    std::string cut_ply = as_ply(rock(), true);
    cut_ply.resize(cut_ply.size() / 2);
    const Bad bad[] = {
        {"OBJ: a NaN coordinate", "obj", "v nan 1 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n"},
        {"OBJ: an index past the end", "obj", tri + "f 1 2 9\n"},
        {"OBJ: an index overflowing 64 bits", "obj", tri + "f 1 2 99999999999999999999\n"},
        {"OBJ: a face of 2 vertices", "obj", tri + "f 1 2\n"},
        {"PLY: a NaN coordinate", "ply", ply + "0 0 0\n1 nan 0\n0 1 0\n3 0 1 2\n"},
        {"PLY: an index past the end", "ply", ply + "0 0 0\n1 0 0\n0 1 0\n3 0 1 7\n"},
        {"PLY: binary, cut in half", "ply", cut_ply},
        {"PLY: a count of 4e9 vertices", "ply",
         "ply\nformat binary_little_endian 1.0\nelement vertex 4000000000\nproperty float x\n"
         "end_header\n"},
        {"STL: binary, cut short", "stl", cut_stl},
    };
    std::printf("%-36s %-9s %-9s\n", "bad file", "hcrt", "assimp");
    for (const Bad& b : bad) {
        bool hcrt_refuses = false;
        try {
            MeshData m;
            const fs::path p = std::string("bad.") + b.ext;
            if (std::string(b.ext) == "obj")
                m = read_obj(b.bytes, p, false);
            else if (std::string(b.ext) == "ply")
                m = read_ply(b.bytes, p);
            else
                m = read_stl(b.bytes, p);
        } catch (const InputError&) {
            hcrt_refuses = true;
        }
        Assimp::Importer importer;
        const aiScene* s = importer.ReadFileFromMemory(b.bytes.data(), b.bytes.size(),
                                                       aiProcess_ValidateDataStructure, b.ext);
        bool finite = true;
        if (s) {
            for (unsigned i = 0; i < s->mNumMeshes; ++i)
                for (unsigned v = 0; v < s->mMeshes[i]->mNumVertices; ++v)
                    for (int a = 0; a < 3; ++a)
                        finite &= std::isfinite(s->mMeshes[i]->mVertices[v][a]);
        }
        const char* assimp = !s ? "refuses" : finite ? "loads" : "loads NaN";
        std::printf("%-36s %-9s %-9s\n", b.what, hcrt_refuses ? "refuses" : "loads", assimp);
    }
    std::printf("\n");
}
#endif

}  // namespace

int main(int argc, char** argv) {
    std::vector<hcrt::bench::RatioSpec> ratios;
    for (const Format& f : kFormats) {
        benchmark::RegisterBenchmark((std::string("mesh_load/hcrt/") + f.name).c_str(), BM_hcrt, &f)
            ->Unit(benchmark::kMillisecond);
#ifdef HCRT_HAVE_ASSIMP
        benchmark::RegisterBenchmark((std::string("mesh_load/assimp/") + f.name).c_str(), BM_assimp,
                                     &f)
            ->Unit(benchmark::kMillisecond);
        ratios.push_back({std::string("assimp / hcrt, ") + f.name,
                          std::string("mesh_load/assimp/") + f.name,
                          std::string("mesh_load/hcrt/") + f.name, ""});
#endif
    }
    benchmark::Initialize(&argc, argv);
    if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
#ifdef HCRT_HAVE_ASSIMP
    robustness_table();
#else
    std::printf("assimp not found at configure time (libassimp-dev): hcrt's readers only\n\n");
#endif
    hcrt::bench::RatioReporter reporter(ratios);
    benchmark::RunSpecifiedBenchmarks(&reporter);
    benchmark::Shutdown();
    return 0;
}
