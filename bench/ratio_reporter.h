#pragma once
// A console reporter that ends with ratios between benchmarks of the same run: timings on
// these machines drift between runs (the effective clock varies from 1.6 to 3.5 GHz), ratios
// measured in one process do not. Ratio specs with a counter compare rates (higher is better).

#include <benchmark/benchmark.h>

#include <algorithm>
#include <cstdio>
#include <map>
#include <string>
#include <vector>

namespace hcrt::bench {

struct RatioSpec {
    std::string label;
    std::string numerator;    // benchmark name
    std::string denominator;  // benchmark name
    std::string counter;      // a counter's name, or "" for the real time per iteration
};

class RatioReporter : public benchmark::ConsoleReporter {
  public:
    // Besides the specs, every "X/embree/Y" is compared with "X/raster/Y" (time ratio).
    explicit RatioReporter(std::vector<RatioSpec> specs = {}) : m_specs(std::move(specs)) {}

    void ReportRuns(const std::vector<Run>& runs) override {
        ConsoleReporter::ReportRuns(runs);
        for (const Run& r : runs) {
            if (r.run_type != Run::RT_Iteration || r.iterations == 0) continue;
            // With --benchmark_repetitions (best with --benchmark_enable_random_interleaving),
            // the least disturbed repetition counts: the shortest time, the highest rate.
            const std::string name = r.benchmark_name();
            const double t = r.GetAdjustedRealTime();
            if (!m_time.count(name) || t < m_time[name]) m_time[name] = t;
            for (const auto& [counter, c] : r.counters) {
                auto [it, fresh] = m_counter[name].try_emplace(counter, c.value);
                if (!fresh) it->second = std::max(it->second, c.value);
            }
            ++m_runs[name];
            auto paired = r.counters.find("speed-up");
            if (paired != r.counters.end()) m_paired[name].push_back(paired->second.value);
        }
    }

    void Finalize() override {
        ConsoleReporter::Finalize();
        bool header = false;
        auto line = [&](const std::string& label, double ratio) {
            if (!header) {
                int reps = 0;
                for (const auto& [name, n] : m_runs)
                    reps = std::max(reps, n);
                std::printf("\n%-64s %10s\n",
                            ("ratios measured in this run (best of " + std::to_string(reps) +
                             " repetitions)")
                                .c_str(),
                            "ratio");
                header = true;
            }
            std::printf("%-64s %9.2fx\n", label.c_str(), ratio);
        };
        for (const auto& [name, t] : m_time) {
            const size_t at = name.find("/embree");
            if (at == std::string::npos) continue;
            std::string other = name;
            other.replace(at, 7, "/raster");
            auto it = m_time.find(other);
            if (it != m_time.end()) line("tile rasterizer over Embree: " + other, t / it->second);
        }
        // Paired benchmarks measure their own ratio per repetition: the median and the range.
        for (auto& [name, values] : m_paired) {
            std::sort(values.begin(), values.end());
            const double median =
                values.size() % 2
                    ? values[values.size() / 2]
                    : 0.5 * (values[values.size() / 2 - 1] + values[values.size() / 2]);
            line("paired, median of " + std::to_string(values.size()) + " (" +
                     format_ratio(values.front()) + " to " + format_ratio(values.back()) +
                     "): " + name,
                 median);
        }
        for (const RatioSpec& s : m_specs) {
            double a = 0, b = 0;
            if (s.counter.empty()) {
                if (!m_time.count(s.numerator) || !m_time.count(s.denominator)) continue;
                a = m_time[s.numerator];
                b = m_time[s.denominator];
            } else {
                if (!m_counter[s.numerator].count(s.counter) ||
                    !m_counter[s.denominator].count(s.counter))
                    continue;
                a = m_counter[s.numerator][s.counter];
                b = m_counter[s.denominator][s.counter];
            }
            if (b != 0) line(s.label, a / b);
        }
    }

  private:
    static std::string format_ratio(double r) {
        char text[32];
        std::snprintf(text, sizeof text, "%.2fx", r);
        return text;
    }
    std::vector<RatioSpec> m_specs;
    std::map<std::string, std::vector<double>> m_paired;  // "speed-up" of each repetition
    std::map<std::string, double> m_time;
    std::map<std::string, std::map<std::string, double>> m_counter;  // rates: the highest
    std::map<std::string, int> m_runs;
};

}  // namespace hcrt::bench
