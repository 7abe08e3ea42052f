// The hcrt command line: every kind of bad input gets one clear message, exit status 2 and no
// output file; good input renders.

#include <doctest/doctest.h>

#include <chrono>

#include <fcntl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <csignal>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

namespace fs = std::filesystem;

namespace {

struct Run {
    int status = -1;
    std::string out, err;
};

// One folder per process (CTest runs the test cases in parallel), removed when it exits.
struct WorkFolder {
    fs::path path = fs::temp_directory_path() / ("hcrt_test_cli_" + std::to_string(::getpid()));
    WorkFolder() {
        fs::remove_all(path);
        fs::create_directories(path);
    }
    ~WorkFolder() {
        std::error_code ignored;
        fs::remove_all(path, ignored);
    }
};

fs::path work_folder() {
    static const WorkFolder folder;
    return folder.path;
}

std::string slurp(const fs::path& p) {
    std::ifstream in(p);
    std::stringstream s;
    s << in.rdbuf();
    return s.str();
}

Run hcrt(const std::string& args) {
    const fs::path dir = work_folder();
    const std::string cmd = std::string("cd '") + dir.string() + "' && '" + HCRT_BINARY + "' " +
                            args + " > out.txt 2> err.txt";
    Run r;
    const int raw = std::system(cmd.c_str());
    r.status = WIFEXITED(raw) ? WEXITSTATUS(raw) : -1;
    r.out = slurp(dir / "out.txt");
    r.err = slurp(dir / "err.txt");
    return r;
}

void write(const std::string& name, const std::string& text) {
    std::ofstream(work_folder() / name) << text;
}

const char* kGood = R"({
  "camera": {"eye": [0, 1, -4], "look_at": [0, 0.5, 0], "fov": 45, "resolution": [24, 16]},
  "render": {"hemicube": 16},
  "materials": {"white": {"diffuse": [0.7, 0.7, 0.7]}, "lamp": {"emission": [5, 5, 5]}},
  "objects": [
    {"type": "polygon", "material": "white", "vertices": [[-2, 0, -2], [-2, 0, 2], [2, 0, 2], [2, 0, -2]]},
    {"type": "polygon", "material": "lamp", "vertices": [[-0.5, 2, -0.5], [0.5, 2, -0.5], [0.5, 2, 0.5], [-0.5, 2, 0.5]]}
  ]
})";

std::string good_with(const std::string& from, const std::string& to) {
    std::string s = kGood;
    const size_t at = s.find(from);
    REQUIRE(at != std::string::npos);
    return s.replace(at, from.size(), to);
}

// Starts hcrt with `args` in the work folder, without waiting for it.
pid_t spawn_hcrt(const std::vector<std::string>& args) {
    const pid_t pid = ::fork();
    if (pid == 0) {
        if (::chdir(work_folder().c_str()) != 0) ::_exit(127);
        std::vector<char*> argv;
        std::string binary = HCRT_BINARY;
        argv.push_back(binary.data());
        std::vector<std::string> copy = args;
        for (std::string& a : copy)
            argv.push_back(a.data());
        argv.push_back(nullptr);
        const int devnull = ::open("/dev/null", O_WRONLY);
        ::dup2(devnull, 1);
        ::dup2(devnull, 2);
        ::execv(HCRT_BINARY, argv.data());
        ::_exit(127);
    }
    return pid;
}

// Waits until process `pid` runs hcrt (the fork has exec'd, which resets the handlers it
// inherited from this test) and catches SIGINT (its handler is installed: /proc's SigCgt mask).
// Waits until process pid runs hcrt and catches SIGINT; fails the test after a minute (a
// process that never gets there is a bug, not a slow machine).
void wait_until_catching(pid_t pid) {
    const fs::path exe = "/proc/" + std::to_string(pid) + "/exe";
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
    auto waited_too_long = [&] { return std::chrono::steady_clock::now() > deadline; };
    for (;;) {
        std::error_code ec;
        if (fs::equivalent(fs::read_symlink(exe, ec), HCRT_BINARY, ec)) break;
        REQUIRE_MESSAGE(!waited_too_long(), "process ", pid, " never became hcrt");
        ::usleep(1000);
    }
    for (;;) {
        REQUIRE_MESSAGE(!waited_too_long(), "process ", pid, " never caught SIGINT");
        std::ifstream status("/proc/" + std::to_string(pid) + "/status");
        std::string line;
        while (std::getline(status, line)) {
            if (line.rfind("SigCgt:", 0) == 0) {
                const unsigned long long mask = std::stoull(line.substr(7), nullptr, 16);
                if (mask & (1ull << (SIGINT - 1))) return;
            }
        }
        ::usleep(1000);
    }
}

int exit_status_of(pid_t pid) {
    int raw = 0;
    ::waitpid(pid, &raw, 0);
    return WIFEXITED(raw) ? WEXITSTATUS(raw) : 128 + WTERMSIG(raw);
}

}  // namespace

TEST_CASE("good input renders, describes and reports its version") {
    write("good.json", kGood);
    fs::remove(work_folder() / "good.png");
    const Run r = hcrt("render good.json -o good.png");
    CHECK(r.status == 0);
    CHECK(fs::exists(work_folder() / "good.png"));
    CHECK(r.err.find("hemi-cubes") != std::string::npos);
    const Run q = hcrt(
        "render good.json -o quiet.exr --quiet --aov --threads 1 --seed 5 --hemicube 8 "
        "--resolution 12x8");
    CHECK(q.status == 0);
    CHECK(q.err.empty());
    CHECK(fs::exists(work_folder() / "quiet.exr"));
    const Run info = hcrt("info good.json");
    CHECK(info.status == 0);
    CHECK(info.out.find("triangles    4") != std::string::npos);
    CHECK(hcrt("--version").out.find("hcrt 0.") != std::string::npos);
    CHECK(hcrt("--help").status == 0);
    const Run cmp = hcrt("compare quiet.exr quiet.exr");
    CHECK(cmp.status == 0);
    CHECK(cmp.out.find("RMSE              0") != std::string::npos);
    // The hemi-cube against the exact integrator, on the floor (object 0) only.
    CHECK(hcrt("render good.json -o exact.exr -q --aov --threads 1 --seed 5 --hemicube 8 "
               "--resolution 12x8 --integrator exact")
              .status == 0);
    const Run floor = hcrt("compare quiet.exr exact.exr --mask 0 --csv --error-image err.exr");
    CHECK(floor.status == 0);
    REQUIRE(floor.out.rfind("rmse,mean_abs,max_abs,mean_rel,max_rel,pixels,nonfinite_a,"
                            "nonfinite_b,mean_ref,max_pixel_rel\n",
                            0) == 0);
    const double rmse = std::stod(floor.out.substr(floor.out.find('\n') + 1));
    // The floor's mean under the exact integrator: the plain report's "mean |B|".
    const Run plain = hcrt("compare quiet.exr exact.exr --mask 0");
    const size_t at = plain.out.find("mean |B|");
    REQUIRE(at != std::string::npos);
    const double mean = std::stod(plain.out.substr(at + 8));
    // The light-directed hemi-cube (the default) takes the unoccluded light's outline exactly.
    CHECK(mean > 0.05);
    CHECK(rmse < 1e-6 * mean);
    // The paper's full hemi-cube of n = 8 misses it by a few percent (7% RMSE here, with the
    // floor's grazing far end); a wrong mask, a black image or a broken comparison is off by
    // ~100%.
    CHECK(hcrt("render good.json -o full.exr -q --aov --threads 1 --seed 5 --hemicube 8 "
               "--resolution 12x8 --set render.light_directed=false")
              .status == 0);
    const Run full = hcrt("compare full.exr exact.exr --mask 0 --csv");
    REQUIRE(full.status == 0);
    const double full_rmse = std::stod(full.out.substr(full.out.find('\n') + 1));
    CHECK(full_rmse > 0.0);
    CHECK(full_rmse < 0.15 * mean);
    CHECK(fs::exists(work_folder() / "err.exr"));
    CHECK(hcrt("compare quiet.exr exact.exr --mask 7").err.find("no pixel of A shows object 7") !=
          std::string::npos);
    const Run line = hcrt("render good.json -o line.png -q --scanline 8=row.csv");
    CHECK(line.status == 0);
    CHECK(slurp(work_folder() / "row.csv").find("x,R,G,B,luminance") == 0);
    // The row is gathered from the parts as they stream out: from bands (PNG) and from tiles
    // (EXR, boxes of 8 pixels) it is the same row.
    const Run banded =
        hcrt("render good.json -o line.png -q --set render.box=8 --scanline 8=banded.csv");
    const Run tiled =
        hcrt("render good.json -o line.exr -q --set render.box=8 --scanline 8=tiled.csv");
    CHECK(banded.status == 0);
    CHECK(tiled.status == 0);
    CHECK(slurp(work_folder() / "banded.csv").size() > 100);
    CHECK(slurp(work_folder() / "banded.csv") == slurp(work_folder() / "tiled.csv"));
}

TEST_CASE("meshes of every format render, a degenerate face as one warning line") {
    for (const char* mesh : {"grid.obj", "grid_be.ply", "grid_binary.stl", "grid.glb"}) {
        CAPTURE(mesh);
        const std::string file = std::string(HCRT_TEST_DATA_DIR) + "/mesh/" + mesh;
        write("mesh.json", good_with("\"objects\": [",
                                     "\"objects\": [{\"type\": \"mesh\", "
                                     "\"file\": \"" +
                                         file + "\", \"material\": \"white\"},"));
        fs::remove(work_folder() / "mesh.png");
        const Run r = hcrt("render mesh.json -o mesh.png --resolution 12x8 --hemicube 8");
        CHECK(r.status == 0);
        CHECK(fs::exists(work_folder() / "mesh.png"));
        const std::string warning = "hcrt: " + file + ": 1 degenerate face skipped\n";
        const bool has_degenerate = std::string(mesh) != "grid.glb";
        CHECK((r.err.find(warning) != std::string::npos) == has_degenerate);
        CHECK(r.err.find("warning") == std::string::npos);  // one line, no library chatter
        const Run quiet = hcrt("render mesh.json -o mesh.png -q --resolution 12x8 --hemicube 8");
        CHECK(quiet.err.empty());
    }
}

TEST_CASE("interrupts: exit status 1 and no file, while loading, rendering or twice") {
    const std::string source = HCRT_SOURCE_DIR;
    struct Case {
        const char* what;
        std::string scene;
        int signal;
        int count;
        useconds_t delay;  // after the handler is installed
    };
    // The rock's 128,880-triangle mesh takes about 0.2 s to load: a signal right after the
    // handler is installed arrives while it loads (exit 130 or 143 before the handler existed
    // from main's first line). The Sierpinski room renders for minutes: a signal 0.5 s in
    // arrives inside an item-buffer box.
    const Case cases[] = {
        {"SIGINT while loading", source + "/scenes/rock.json", SIGINT, 1, 0},
        {"SIGTERM while loading", source + "/scenes/rock.json", SIGTERM, 1, 0},
        {"SIGINT while rendering", source + "/scenes/sierpinski-room.json", SIGINT, 1, 500000},
        {"SIGTERM while rendering", source + "/scenes/sierpinski-room.json", SIGTERM, 1, 500000},
        {"SIGINT twice", source + "/scenes/sierpinski-room.json", SIGINT, 2, 500000},
    };
    for (const Case& c : cases) {
        CAPTURE(c.what);
        fs::remove(work_folder() / "cut.png");
        const pid_t pid = spawn_hcrt({"render", c.scene, "-o", "cut.png", "--quiet"});
        REQUIRE(pid > 0);
        wait_until_catching(pid);
        ::usleep(c.delay);
        for (int k = 0; k < c.count; ++k)
            ::kill(pid, c.signal);
        CHECK(exit_status_of(pid) == 1);
        CHECK_FALSE(fs::exists(work_folder() / "cut.png"));
        for (const auto& entry : fs::directory_iterator(work_folder()))
            CHECK(entry.path().filename().string().rfind(".cut.tmp", 0) != 0);
    }
}

TEST_CASE("SIGKILL while rendering leaves no file: the output has no name until it is whole") {
    // No handler runs on SIGKILL (mpirun sends it a second after SIGTERM), so nothing may
    // depend on one: the image being written has no name in the folder.
    const std::string scene = std::string(HCRT_SOURCE_DIR) + "/scenes/sierpinski-room.json";
    for (const char* name : {"killed.png", "killed.exr"}) {
        CAPTURE(name);
        fs::remove(work_folder() / name);
        const pid_t pid = spawn_hcrt({"render", scene, "-o", name, "--quiet"});
        REQUIRE(pid > 0);
        wait_until_catching(pid);
        ::usleep(500000);
        ::kill(pid, SIGKILL);
        CHECK(exit_status_of(pid) == 128 + SIGKILL);
        for (const auto& entry : fs::directory_iterator(work_folder())) {
            const std::string file = entry.path().filename().string();
            CHECK(file != name);
            CHECK(file.rfind(".killed.tmp", 0) != 0);
        }
    }
}

TEST_CASE(
    "--checkpoint: an interrupted render resumes to the same bytes, and another's is refused") {
    const std::string scene = std::string(HCRT_SOURCE_DIR) + "/scenes/default.json";
    const std::string size = " --resolution 1024x768 -q";
    const fs::path dir = work_folder();
    for (const char* f : {"whole.exr", "ck.exr", "ck.exr.checkpoint"})
        fs::remove(dir / f);
    REQUIRE(hcrt("render " + scene + " -o whole.exr" + size).status == 0);
    // The same render, with its checkpoint, is whole too and leaves no checkpoint behind.
    REQUIRE(hcrt("render " + scene + " -o ck.exr --checkpoint" + size).status == 0);
    CHECK(slurp(dir / "ck.exr") == slurp(dir / "whole.exr"));
    CHECK_FALSE(fs::exists(dir / "ck.exr.checkpoint"));
    fs::remove(dir / "ck.exr");

    // Interrupted once its checkpoint holds the pre-pass and some boxes (the pre-pass is about
    // 3 MB, mostly irradiance records; each box 49 kB; the whole 12.4 MB), on one thread.
    const pid_t pid = spawn_hcrt({"render", scene, "-o", "ck.exr", "--checkpoint", "--threads", "1",
                                  "--resolution", "1024x768", "-q"});
    REQUIRE(pid > 0);
    wait_until_catching(pid);
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
    for (;;) {
        std::error_code ec;
        const uintmax_t bytes = fs::file_size(dir / "ck.exr.checkpoint", ec);
        if (!ec && bytes > 4'000'000) break;
        REQUIRE_MESSAGE(std::chrono::steady_clock::now() < deadline,
                        "the checkpoint never grew past 4 MB");
        int raw = 0;
        REQUIRE_MESSAGE(::waitpid(pid, &raw, WNOHANG) == 0,
                        "the render ended before its interrupt");
        ::usleep(1000);
    }
    ::kill(pid, SIGINT);
    CHECK(exit_status_of(pid) == 1);
    CHECK_FALSE(fs::exists(dir / "ck.exr"));
    REQUIRE(fs::exists(dir / "ck.exr.checkpoint"));
    // A torn record at its end, as a process killed while writing leaves.
    std::ofstream(dir / "ck.exr.checkpoint", std::ios::app | std::ios::binary)
        << std::string("\x01\x00\x00", 3);
    fs::copy_file(dir / "ck.exr.checkpoint", dir / "kept.checkpoint",
                  fs::copy_options::overwrite_existing);

    // Resumed on two threads: the stored boxes and pre-pass are used, the rest rendered.
    const Run resumed = hcrt("render " + scene + " -o ck.exr --checkpoint --resolution 1024x768");
    REQUIRE(resumed.status == 0);
    CHECK(resumed.err.find("resuming from ck.exr.checkpoint: ") != std::string::npos);
    CHECK(resumed.err.find("the pre-pass solved; its damaged last record was dropped") !=
          std::string::npos);
    const size_t at = resumed.err.find("checkpoint: ");
    REQUIRE(at != std::string::npos);
    const int done = std::atoi(resumed.err.c_str() + at + 12);
    CHECK(done > 0);
    CHECK(done < 192);
    CHECK(slurp(dir / "ck.exr") == slurp(dir / "whole.exr"));
    CHECK_FALSE(fs::exists(dir / "ck.exr.checkpoint"));

    // The same checkpoint for another render (another size, another seed), or a file that is
    // not one: one line naming it, exit 2, no image.
    struct Case {
        std::string args, checkpoint, message;
    };
    const Case cases[] = {
        {"--resolution 1024x760", "kept.checkpoint",
         "ck2.exr.checkpoint: the header: the checkpoint was made for another scene or other "
         "settings"},
        {"--resolution 1024x768 --seed 7", "kept.checkpoint", "made for another scene"},
        {"--resolution 1024x768", "good.json", "ck2.exr.checkpoint: the header: not a checkpoint"},
    };
    write("good.json", kGood);
    for (const Case& c : cases) {
        CAPTURE(c.args);
        fs::remove(dir / "ck2.exr");
        fs::copy_file(dir / c.checkpoint, dir / "ck2.exr.checkpoint",
                      fs::copy_options::overwrite_existing);
        const Run r = hcrt("render " + scene + " -o ck2.exr --checkpoint " + c.args);
        CHECK(r.status == 2);
        CHECK(r.err.find(c.message) != std::string::npos);
        CHECK(std::count(r.err.begin(), r.err.end(), '\n') == 1);
        CHECK_FALSE(fs::exists(dir / "ck2.exr"));
    }
}

TEST_CASE("compare: NaN and infinite pixels fail it, and a PFM header must match its length") {
    // 2 x 1 colour PFMs, little-endian: one finite, one with a NaN, one with an infinity.
    auto pfm = [](float second) {
        std::string bytes = "PF\n2 1\n-1.0\n";
        const float values[6] = {0.5f, 0.5f, 0.5f, second, 0.25f, 0.25f};
        bytes.append(reinterpret_cast<const char*>(values), sizeof values);
        return bytes;
    };
    write("finite.pfm", pfm(0.25f));
    write("nan.pfm", pfm(std::nanf("")));
    write("inf.pfm", pfm(std::numeric_limits<float>::infinity()));
    const Run same = hcrt("compare finite.pfm finite.pfm");
    CHECK(same.status == 0);
    CHECK(same.out.find("non-finite        0 pixels in A, 0 in B") != std::string::npos);
    for (const char* bad : {"nan.pfm", "inf.pfm"}) {
        CAPTURE(bad);
        const Run r = hcrt(std::string("compare finite.pfm ") + bad);
        CHECK(r.status == 1);
        CHECK(r.out.find("non-finite        0 pixels in A, 1 in B") != std::string::npos);
        CHECK(r.out.find("pixels compared   1\n") != std::string::npos);
        CHECK(r.err.find("the comparison fails") != std::string::npos);
        const Run csv = hcrt(std::string("compare ") + bad + " finite.pfm --csv");
        CHECK(csv.status == 1);
        // pixels, nonfinite_a, nonfinite_b: 1 compared, 1 non-finite in A, 0 in B.
        CHECK(csv.out.find(",1,1,0,") != std::string::npos);
    }
    write("huge.pfm", "PF\n100000 100000\n-1.0\n");
    const Run huge = hcrt("compare huge.pfm finite.pfm");
    CHECK(huge.status == 2);
    CHECK(huge.err.find("huge.pfm: the header: a 100000 x 100000 PFM holds 120000000000 bytes "
                        "of pixels, but the file has 0") != std::string::npos);
}

TEST_CASE("the same scene and seed give the same bytes in every format, a second apart") {
    write("good.json", kGood);
    const char* formats[] = {".exr", ".tif", ".png", ".pfm", ".hdr", ".jpg"};
    const std::string common = " -q --aov --resolution 12x8 --hemicube 8 --seed 3";
    for (int run = 1; run <= 2; ++run) {
        for (const char* ext : formats) {
            const std::string name = "same" + std::to_string(run) + ext;
            const Run r = hcrt("render good.json -o " + name + common);
            REQUIRE_MESSAGE(r.status == 0, r.err);
        }
        if (run == 1) ::usleep(1100000);  // an embedded date-time would now differ
    }
    for (const char* ext : formats) {
        CAPTURE(ext);
        const std::string first = slurp(work_folder() / (std::string("same1") + ext));
        CHECK(!first.empty());
        CHECK(first == slurp(work_folder() / (std::string("same2") + ext)));
    }
}

TEST_CASE("a render of over a million triangles says so, with its memory, before it starts") {
    write("good.json", kGood);
    write("sphere.json", good_with("\"objects\": [",
                                   "\"objects\": [{\"type\": \"sphere\", \"material\": "
                                   "\"white\", \"center\": [0, 1, 0], \"radius\": 0.2, "
                                   "\"tessellation\": 1024},"));
    const Run r = hcrt("render sphere.json -o sphere.png --resolution 4x4 --hemicube 8");
    CHECK(r.status == 0);
    CHECK_MESSAGE(
        r.err.rfind("hcrt: sphere.json: 1046532 triangles; the render will take about ", 0) == 0,
        r.err);
    CHECK(r.err.find(" MB of memory\n") != std::string::npos);
    CHECK(hcrt("render good.json -o small.png --resolution 4x4 --hemicube 8")
              .err.find("triangles;") == std::string::npos);
}

TEST_CASE("--crop writes only the crop") {
    write("good.json", kGood);
    const Run r = hcrt("render good.json -o crop.pfm -q --crop 4,2,10,7 --scanline 3=row.csv");
    CHECK(r.status == 0);
    CHECK(slurp(work_folder() / "crop.pfm").rfind("PF\n6 5\n", 0) == 0);
    // The scanline's x are the frame's: the crop's first column is x = 4.
    CHECK(slurp(work_folder() / "row.csv").find("\n4,") != std::string::npos);
    const Run outside =
        hcrt("render good.json -o crop.pfm -q --crop 4,2,10,7 --scanline 9=row.csv");
    CHECK(outside.status == 2);
    CHECK(outside.err.find("--scanline: row 9 is outside the crop (rows 2 to 6)") !=
          std::string::npos);
}

TEST_CASE("plate2 writes every image, plot and the table, and nothing without its scenes") {
    const fs::path out = work_folder() / "plate2";
    fs::remove_all(out);
    const Run bad = hcrt("plate2 -o plate2 --scenes nowhere --quiet");
    CHECK(bad.status == 2);
    CHECK(bad.err.find("plate2-thin.json: the scene file does not exist") != std::string::npos);
    CHECK(!fs::exists(out));
    const Run r = hcrt("plate2 -o plate2 --quiet --threads 2 --resolution 12x12 --scenes '" +
                       std::string(HCRT_SOURCE_DIR) + "/scenes'");
    CHECK(r.status == 0);
    int png = 0, svg = 0;
    for (const fs::directory_entry& e : fs::directory_iterator(out)) {
        png += e.path().extension() == ".png";
        svg += e.path().extension() == ".svg";
    }
    // a-h at n = 32 and 64, the light-directed i-k once each, and the two exact references.
    CHECK(png == 21);
    CHECK(svg == 11);
    const std::string table = slurp(out / "plate2.md");
    CHECK(table.find("| h | larger light, no anti-aliasing | 64 |") != std::string::npos);
    CHECK(table.find("| i | light-directed, orientation jitter | K = 16 |") != std::string::npos);
    CHECK(table.find("12x12 pixels") != std::string::npos);
}

TEST_CASE("bad input: one message, exit status 2, no output file") {
    write("good.json", kGood);
    write("syntax.json", "{\n  \"camera\": {\"eye\": [0, 1, -4],\n}\n");
    write("nan.json", good_with("\"fov\": 45", "\"fov\": NaN"));
    write("unknown.json", good_with("\"fov\": 45", "\"fov\": 45, \"zoom\": 2"));
    write("type.json", good_with("\"fov\": 45", "\"fov\": \"wide\""));
    write("red_wall.json",
          good_with("[[-2, 0, -2], [-2, 0, 2], [2, 0, 2], [2, 0, -2]]",
                    "[[552.8, 0, 0], [549.6, 0, 559.2], [556, 548.8, 559.2], [556, 548.8, 0]]"));
    write("material.json", good_with("\"material\": \"white\"", "\"material\": \"whit\""));
    write("obj.json", good_with("\"objects\": [",
                                "\"objects\": [{\"type\": \"mesh\", \"file\": \"missing.obj\", "
                                "\"material\": \"white\"},"));
    write("up.json", good_with("\"fov\": 45", "\"fov\": 45, \"up\": [0, -0.5, 4]"));
    write("ball.json", good_with("\"objects\": [",
                                 "\"objects\": [{\"type\": \"sphere\", \"material\": \"white\", "
                                 "\"center\": [0, 1, 0], \"radius\": 0.5, \"tessellation\": 16},"));
    write("mesh_zero.json", good_with("\"objects\": [",
                                      "\"objects\": [{\"type\": \"mesh\", \"file\": "
                                      "\"zero.obj\", \"material\": \"white\"},"));
    fs::remove(work_folder() / "zero.obj");
    fs::create_symlink("/dev/zero", work_folder() / "zero.obj");
    write("nan.obj", "v nan 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
    write("mesh_nan.json", good_with("\"objects\": [",
                                     "\"objects\": [{\"type\": \"mesh\", \"file\": "
                                     "\"nan.obj\", \"material\": \"white\"},"));
    std::string spheres;
    for (int i = 0; i < 1000; ++i) {
        spheres +=
            "{\"type\": \"sphere\", \"material\": \"white\", \"center\": [0, 1, 0], "
            "\"radius\": 0.1, \"tessellation\": 1024},";
    }
    write("spheres.json", good_with("\"objects\": [", "\"objects\": [" + spheres));
    write("twice.json", good_with("\"fov\": 45", "\"fov\": 45, \"fov\": 30"));
    write("bowtie.json", good_with("[[-2, 0, -2], [-2, 0, 2], [2, 0, 2], [2, 0, -2]]",
                                   "[[-2, 0, -2], [2, 0, 2], [-2, 0, 2], [2, 0, -2]]"));
    write("huge.json", good_with("[[-2, 0, -2], [-2, 0, 2], [2, 0, 2], [2, 0, -2]]",
                                 "[[0, 0, 0], [1e308, 0, 0], [0, 0, 1e308]]"));
    write("tiny_sphere.json", good_with("\"objects\": [",
                                        "\"objects\": [{\"type\": \"sphere\", \"material\": "
                                        "\"white\", \"center\": [0, 0, 0], \"radius\": 1e-300},"));
    fs::remove(work_folder() / "loop.json");
    fs::create_symlink(work_folder() / "loop.json", work_folder() / "loop.json");
    // A PNG, and the same PNG cut short inside its sRGB chunk.
    REQUIRE(hcrt("render good.json -o image.png -q --resolution 8x8 --hemicube 8").status == 0);
    write("cut.png", slurp(work_folder() / "image.png").substr(0, 60));
    write("no_mtl.obj", "mtllib missing.mtl\nv 0 0 0\nv 1 0 0\nv 0 0 1\nusemtl x\nf 1 2 3\n");
    write("no_mtl.json", good_with("\"objects\": [",
                                   "\"objects\": [{\"type\": \"mesh\", "
                                   "\"file\": \"no_mtl.obj\"},"));
    fs::remove(work_folder() / "null.png");
    fs::create_symlink("/dev/null", work_folder() / "null.png");
    write("degenerate.json",
          good_with("[[-0.5, 2, -0.5], [0.5, 2, -0.5], [0.5, 2, 0.5], [-0.5, 2, 0.5]]",
                    "[[0, 2, 0], [1, 2, 0], [2, 2, 0]]"));
    struct Case {
        const char* args;
        const char* fragment;
    };
    const Case cases[] = {
        {"render missing.json -o a.png", "missing.json: the scene file does not exist"},
        {"render syntax.json -o a.png", "syntax.json: line 3, column 1: JSON syntax error"},
        {"render nan.json -o a.png", "nan.json: line 2"},
        {"render unknown.json -o a.png", "unknown.json: camera.zoom: unknown key 'zoom'"},
        {"render type.json -o a.png", "type.json: camera.fov: expected a number, got a string"},
        {"render red_wall.json -o a.png",
         "red_wall.json: objects[0].vertices: the polygon is not planar"},
        {"render degenerate.json -o a.png",
         "degenerate.json: objects[1].vertices: the polygon has zero area"},
        {"render material.json -o a.png", "unknown material 'whit' (did you mean 'white'?)"},
        {"render obj.json -o a.png", "obj.json: objects[0].file: the mesh file"},
        {"render up.json -o a.png", "camera.up: the up vector is parallel to the view direction"},
        {"render good.json -o a.png --resolution 0x10",
         "--resolution 0x10: 0 is out of range (1 to 16384)"},
        {"render good.json -o a.png --resolution 1000000x10",
         "--resolution 1000000x10: 1000000 is out of range"},
        {"render good.json -o a.png --resolution big", "--resolution big: expected WIDTHxHEIGHT"},
        {"render good.json -o a.png --hemicube 9",
         "--hemicube 9: the hemi-cube resolution must be even"},
        {"render good.json -o a.png --set render.hemicub=64",
         "unknown key 'hemicub' (did you mean 'hemicube'?)"},
        {"render good.json -o a.png --set render.xy_jitter=maybe",
         "--set render.xy_jitter=maybe: expected true or false"},
        {"render good.json -o a.bmp", "unknown image extension '.bmp'"},
        {"render good.json -o nowhere/a.png", "the folder 'nowhere' does not exist"},
        {"render good.json -o /proc/a.png",
         "/proc/a.png: cannot create a file in the folder '/proc'"},
        {"render good.json -o null.png",
         "null.png: the output image exists and is not a regular file"},
        {"render good.json -o a.png --scanline 3=/proc/row.csv",
         "/proc/row.csv: cannot create a file in the folder '/proc'"},
        {"compare good.json good.json --error-image /proc/e.exr",
         "/proc/e.exr: cannot create a file in the folder '/proc'"},
        {"render good.json -o a.png --crop 0,0,99,99", "--crop: expected X0,Y0,X1,Y1"},
        {"render good.json -o a.png --threads -1", "--threads: Value -1 not in range 0 to 4096"},
        {"render good.json -o a.png --seed -1",
         "--seed -1: -1 is out of range (0 to 9007199254740992)"},
        {"render good.json -o a.png --seed 99999999999999999999999",
         "--seed 99999999999999999999999: 1e+23 is out of range"},
        {"render good.json -o a.png --seed x", "--seed x: expected a number"},
        {"render good.json -o a.png --hemicube 0", "--hemicube 0: 0 is out of range (8 to 512)"},
        {"compare good.json good.json --mask -1", "--mask -1: expected an object index"},
        {"render good.json -o a.png --scanline 99=row.csv",
         "--scanline: row 99 is outside the image"},
        {"render good.json -o a.png --scanline 3=row.txt", "the file must end in .csv or .svg"},
        {"render good.json -o a.png --frobnicate", "frobnicate"},
        {"render good.json -o a.png --integrator fast",
         "--integrator: fast not in {hemicube,exact,auto}"},
        {"render ball.json -o a.png --set render.indirect=radiosity --set render.patch_size=1e-9",
         "ball.json: render.indirect: radiosity over"},
        {"render good.json -o a.png --set render.indirect=bounce",
         "--set render.indirect=bounce: 'bounce' is not one of 'none', 'radiosity'"},
        {"render good.json", "--output is required"},
        {"", "A subcommand is required"},
        {"compare a.exr good.json", "a.exr: the image does not exist"},
        {"render spheres.json -o a.png",
         "spheres.json: objects: the spheres and cylinders alone make about 1048576000 "
         "triangles"},
        {"info twice.json",
         "twice.json: line 2, column 73: the key 'fov' is given twice in one "
         "object (line 2, column 62 and line 2, column 73)"},
        {"info bowtie.json", "the polygon intersects itself: parts of it wind opposite ways"},
        {"info huge.json", "vertex 1 has a coordinate of magnitude over 1e+150 (1e+308)"},
        {"info tiny_sphere.json", "objects[0].radius: 1e-300 is out of range (1e-30 to 1e+30)"},
        {"info loop.json", "loop.json: the scene file is a symbolic link loop"},
        {"info image.png", "image.png: not a scene file (it looks like a PNG image)"},
        {"render no_mtl.json -o a.png", "missing.mtl: the MTL file does not exist"},
        {"compare cut.png cut.png", "cut.png: byte 49: the file ends inside a chunk"},
        {"compare /dev/zero good.json",
         "/dev/zero: the image is a character device; only regular files are read"},
        {"render mesh_zero.json -o a.png", "the mesh file is a character device"},
        {"render mesh_nan.json -o a.png", "nan.obj: line 1: the coordinate 'nan' is not a finite"},
        {"compare good.json good.json", "good.json: cannot read the image"},
    };
    for (const Case& c : cases) {
        const std::string args = c.args;
        CAPTURE(args);
        fs::remove(work_folder() / "a.png");
        fs::remove(work_folder() / "a.bmp");
        const Run r = hcrt(c.args);
        CHECK(r.status == 2);
        CHECK_MESSAGE(r.err.find(c.fragment) != std::string::npos, r.err);
        CHECK(r.err.rfind("hcrt: ", 0) == 0);
        // One line: only CLI11's usage errors add a second, the pointer to --help.
        const size_t lines = std::count(r.err.begin(), r.err.end(), '\n');
        CHECK(lines == (r.err.find("Run 'hcrt --help'") == std::string::npos ? 1u : 2u));
        CHECK_FALSE(fs::exists(work_folder() / "a.png"));
        CHECK_FALSE(fs::exists(work_folder() / "a.bmp"));
    }
    // No temporary files left behind either.
    for (const auto& e : fs::directory_iterator(work_folder()))
        CHECK(e.path().filename().string().find(".tmp") == std::string::npos);
}
