// Benchmark main: runs the registered benchmarks and then prints, for every benchmark whose
// name contains "/embree", the ratio of the Embree time to the matching "/raster" one (same
// name otherwise), measured in this same process. Timings drift between runs on these
// machines; ratios from one run do not.

#include <benchmark/benchmark.h>

#include <cstdio>
#include <map>
#include <string>

namespace {

class RatioReporter : public benchmark::ConsoleReporter {
  public:
    void ReportRuns(const std::vector<Run>& runs) override {
        ConsoleReporter::ReportRuns(runs);
        for (const Run& r : runs) {
            if (r.run_type != Run::RT_Iteration || r.iterations == 0) continue;
            m_time[r.benchmark_name()] = r.GetAdjustedRealTime();
        }
    }
    void Finalize() override {
        ConsoleReporter::Finalize();
        bool header = false;
        for (const auto& [name, t] : m_time) {
            const size_t at = name.find("/embree");
            if (at == std::string::npos) continue;
            std::string other = name;
            other.replace(at, 7, "/raster");
            auto it = m_time.find(other);
            if (it == m_time.end()) continue;
            if (!header) {
                std::printf("\n%-60s %12s\n", "speed-up of the tile rasterizer over Embree",
                            "ratio");
                header = true;
            }
            std::printf("%-60s %11.2fx\n", other.c_str(), t / it->second);
        }
    }

  private:
    std::map<std::string, double> m_time;
};

}  // namespace

int main(int argc, char** argv) {
    benchmark::Initialize(&argc, argv);
    if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
    RatioReporter reporter;
    benchmark::RunSpecifiedBenchmarks(&reporter);
    benchmark::Shutdown();
    return 0;
}
