#include "render/distributed/distributed.h"

#include <dlfcn.h>

#include <algorithm>
#include <bit>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <stdexcept>
#include <vector>

#include "core/random.h"
#include "render/distributed/mpi_plugin.h"

namespace hcrt {
namespace {

// Where libhcrt_mpi.so may be: beside the executable or in ../lib from it, else where this
// build put it.
std::vector<std::string> mpi_candidates() {
    std::vector<std::string> paths;
    std::error_code ec;
    const std::filesystem::path exe = std::filesystem::read_symlink("/proc/self/exe", ec);
    if (!ec) {
        paths.push_back((exe.parent_path() / "libhcrt_mpi.so").string());
        paths.push_back((exe.parent_path() / ".." / "lib" / "libhcrt_mpi.so").string());
    }
#ifdef HCRT_MPI_LIBRARY
    paths.push_back(HCRT_MPI_LIBRARY);
#endif
    return paths;
}

const detail::MpiPlugin* load_mpi(std::string& error) {
    for (const std::string& path : mpi_candidates()) {
        std::error_code ec;
        if (!std::filesystem::exists(path, ec)) continue;
        // RTLD_GLOBAL: Open MPI loads its own components with dlopen and needs libmpi's
        // symbols visible to them.
        void* handle = ::dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL);
        if (!handle) {
            error = ::dlerror();
            continue;
        }
        using Entry = const detail::MpiPlugin* (*)();
        const auto entry = reinterpret_cast<Entry>(::dlsym(handle, "hcrt_mpi_plugin"));
        const detail::MpiPlugin* plugin = entry ? entry() : nullptr;
        if (plugin && plugin->version == detail::kMpiPluginVersion) return plugin;
        error = path + " is not this build's MPI library";
    }
    if (error.empty()) error = "this hcrt was built without MPI (libhcrt_mpi.so was not found)";
    return nullptr;
}

const detail::MpiPlugin* g_mpi = nullptr;

// The job's size from the launcher's environment: Open MPI's, or PMI's (MPICH, Slurm).
int launched_size() {
    for (const char* name : {"OMPI_COMM_WORLD_SIZE", "PMI_SIZE", "PMIX_SIZE"}) {
        if (const char* v = std::getenv(name)) return std::max(1, std::atoi(v));
    }
    return 1;
}

// RenderStats as numbers, in a fixed order, for summing over ranks (the wall time is rank
// 0's, which spans the others').
std::vector<double> flatten(const RenderStats& s) {
    return {s.item_buffer_seconds,
            s.shading_seconds,
            double(s.threads),
            double(s.pixels),
            double(s.boxes),
            double(s.samples),
            double(s.subdivisions),
            double(s.hemicubes),
            double(s.windows),
            double(s.window_pixels),
            double(s.windows_clear),
            double(s.windows_outline_clear),
            double(s.windows_umbra),
            double(s.shaft_cubes),
            double(s.shaft_bytes),
            double(s.frusta),
            double(s.primary_item_buffer),
            double(s.primary_candidates),
            double(s.primary_ray_cast),
            double(s.exact_evaluations),
            double(s.gathers),
            double(s.interpolated),
            double(s.raster.triangles_submitted),
            double(s.raster.triangles_setup),
            double(s.raster.pixels_written)};
}

}  // namespace

class Distributed::RemoteExchange : public BoxExchange {
  public:
    long next() override { return g_mpi->request(); }
    void done(size_t i, const Image& pixels) override {
        g_mpi->send_result(static_cast<long>(i), pixels.pixels.data(), pixels.pixels.size());
    }
};

std::unique_ptr<Distributed> Distributed::join_if_launched() {
    if (launched_size() <= 1) return nullptr;
    std::string error;
    if (!g_mpi) g_mpi = load_mpi(error);
    if (!g_mpi) throw std::runtime_error("cannot run under mpirun: " + error);
    std::unique_ptr<Distributed> d(new Distributed());
    if (!g_mpi->init(d->m_rank, d->m_size, error))
        throw std::runtime_error("cannot run under mpirun: " + error);
    d->m_exchange = std::make_unique<RemoteExchange>();
    return d;
}

Distributed::~Distributed() {
    g_mpi->finalize();
}

std::function<std::string(BoxQueue&)> Distributed::server() {
    return [](BoxQueue& queue) {
        detail::ServeHooks hooks;
        hooks.take = [&queue](bool& must_wait) { return queue.try_take(must_wait); };
        hooks.done = [&queue](long box, const float* pixels, size_t count) {
            if (box < 0 || static_cast<size_t>(box) >= queue.size())
                throw std::runtime_error("a rank sent box " + std::to_string(box) + " of " +
                                         std::to_string(queue.size()));
            const PixelRect k = queue.kept(static_cast<size_t>(box));
            const size_t expected =
                size_t(k.x1 - k.x0) * size_t(k.y1 - k.y0) * queue.channel_count();
            if (count != expected) {
                throw std::runtime_error("a rank sent " + std::to_string(count) +
                                         " values for box " + std::to_string(box) + ", not " +
                                         std::to_string(expected));
            }
            queue.done_elsewhere(static_cast<size_t>(box), pixels);
        };
        hooks.stopped = [&queue] { return queue.stopped(); };
        try {
            return g_mpi->serve(hooks);
        } catch (const std::exception& e) {
            return std::string(e.what());
        }
    };
}

BoxExchange& Distributed::exchange() {
    return *m_exchange;
}

void Distributed::finished() {
    g_mpi->send_finished();
}

void Distributed::failed(const std::string& why) {
    g_mpi->send_failed(why);
}

std::string Distributed::agree(const std::string& error, uint64_t fingerprint) {
    uint64_t lo = 0, hi = 0;
    const auto size = static_cast<uint64_t>(m_size), rank = static_cast<uint64_t>(m_rank);
    g_mpi->min_max(error.empty() ? size : rank, lo, hi);
    if (lo < size) {
        if (lo != rank) return "-";
        return m_rank == 0 ? error : "rank " + std::to_string(m_rank) + ": " + error;
    }
    g_mpi->min_max(fingerprint, lo, hi);
    if (lo == hi) return "";
    if (m_rank != 0) return "-";
    return "the ranks of this job loaded different scenes or settings: every rank must read "
           "the same files (a shared file system, or the same copies on every machine)";
}

int Distributed::sum_to_root(int value) {
    std::vector<double> v{double(value)};
    g_mpi->sum_to_root(v);
    return static_cast<int>(v[0]);
}

void Distributed::all_gather(std::vector<double>& values, const std::vector<int>& counts) {
    g_mpi->all_gather(values, counts);
}

void Distributed::broadcast(std::vector<double>& values) {
    // Two gathers in which only rank 0 has a block: first its size, then the values.
    std::vector<int> counts(static_cast<size_t>(m_size), 0);
    counts[0] = 1;
    std::vector<double> size{root() ? double(values.size()) : 0.0};
    all_gather(size, counts);
    counts[0] = static_cast<int>(size[0]);
    values.resize(static_cast<size_t>(counts[0]));
    all_gather(values, counts);
}

RenderStats Distributed::sum_to_root(const RenderStats& stats) {
    std::vector<double> v = flatten(stats);
    g_mpi->sum_to_root(v);
    if (!root()) return stats;
    RenderStats s = stats;  // the radiosity pre-pass's, the same on every rank: rank 0's
    size_t i = 0;
    s.item_buffer_seconds = v[i++];
    s.shading_seconds = v[i++];
    s.threads = static_cast<int>(v[i++]);
    uint64_t* const counters[] = {&s.pixels,
                                  &s.boxes,
                                  &s.samples,
                                  &s.subdivisions,
                                  &s.hemicubes,
                                  &s.windows,
                                  &s.window_pixels,
                                  &s.windows_clear,
                                  &s.windows_outline_clear,
                                  &s.windows_umbra,
                                  &s.shaft_cubes,
                                  &s.shaft_bytes,
                                  &s.frusta,
                                  &s.primary_item_buffer,
                                  &s.primary_candidates,
                                  &s.primary_ray_cast,
                                  &s.exact_evaluations,
                                  &s.gathers,
                                  &s.interpolated,
                                  &s.raster.triangles_submitted,
                                  &s.raster.triangles_setup,
                                  &s.raster.pixels_written};
    for (uint64_t* field : counters) {
        *field = static_cast<uint64_t>(v[i++]);
    }
    return s;
}

void Distributed::abort(int code) {
    g_mpi->abort(code);
    std::_Exit(code);
}

uint64_t scene_fingerprint(const Scene& scene) {
    uint64_t h = 0x6863727400000001ull;
    const auto add = [&h](double v) { h = hash_combine(h, std::bit_cast<uint64_t>(v)); };
    const auto add_vec = [&add](const Vec3& v) {
        add(v.x);
        add(v.y);
        add(v.z);
    };
    for (const Vec3& p : scene.positions)
        add_vec(p);
    for (const Triangle& t : scene.triangles) {
        h = hash_combine(h, t.v[0]);
        h = hash_combine(h, uint64_t{t.v[1]} << 32 | t.v[2]);
        h = hash_combine(h, t.polygon);
    }
    for (const Material& m : scene.materials) {
        add_vec(m.diffuse);
        add_vec(m.specular);
        add_vec(m.emission);
        add(m.frustum_angle);
        add(m.lobe_exponent);
        add(double(m.frustum_resolution));
    }
    const Camera& c = scene.camera;
    add_vec(c.eye);
    add_vec(c.look_at);
    add_vec(c.up);
    add(c.fov_deg);
    const RenderSettings& r = scene.render;
    for (double v : {double(c.width),
                     double(c.height),
                     double(r.integrator),
                     double(r.hemicube),
                     double(r.light_directed),
                     double(r.emitter_resolution),
                     double(r.exact_outline),
                     double(r.form_factors),
                     double(r.xy_jitter),
                     double(r.orientation_jitter),
                     double(r.adaptive_depth),
                     r.adaptive_threshold,
                     double(r.adaptive_measure),
                     double(r.grid),
                     double(r.reflection_depth),
                     r.clip,
                     double(r.box),
                     double(r.indirect),
                     r.patch_size,
                     r.radiosity_tolerance,
                     double(r.gather_hemicube),
                     double(r.irradiance_cache),
                     r.irradiance_accuracy,
                     double(r.irradiance_min_spacing),
                     double(r.irradiance_max_spacing),
                     double(r.irradiance_hemicube),
                     r.offset_share}) {
        add(v);
    }
    return hash_combine(h, r.seed);
}

}  // namespace hcrt
