#pragma once
// Which rows of the form-factor matrix one process builds and iterates when the radiosity
// pre-pass is split over the processes of an MPI job, and how their values reach every
// process.
//
// The rows (patch sides) are dealt to the parts in runs of kPartRun, round robin, so that each
// part has rows from all over the scene. `order` lists them part by part, each part's
// ascending: the layout in which share() gives each part's values of its rows to every part.
// One part (no split) owns every row, in order.

#include <cstddef>
#include <cstdint>
#include <functional>
#include <span>
#include <vector>

namespace hcrt {

// The split a process is told about: it is part `part` of `parts`, and `share`, which every
// part calls at the same points, gives every part every part's block of values (each part
// passes its own block in place; `counts` are the blocks' sizes in part order).
struct RowSplit {
    int part = 0, parts = 1;
    std::function<void(std::vector<double>& values, const std::vector<int>& counts)> share;
};

class RowPartition {
  public:
    static constexpr size_t kPartRun = 64;

    RowPartition(size_t rows, const RowSplit& split);

    bool split() const { return m_parts > 1; }
    // This part's rows, ascending.
    std::span<const uint32_t> own() const {
        return std::span<const uint32_t>(m_order).subspan(m_own_begin, m_own_end - m_own_begin);
    }
    // Every part's sum of `value` (the value itself when not split).
    size_t sum(size_t value) const;
    // Values of `width` doubles per row: own(row, values) fills this part's rows, and once
    // they are shared, all(row, values) reads every row's. (Not split: only own.)
    template <typename Own, typename All>
    void share(int width, Own&& own, All&& all) const;

  private:
    void share_values(std::vector<double>& values, int width) const;

    int m_parts = 1;
    RowSplit m_split;
    std::vector<uint32_t> m_order;
    std::vector<size_t> m_part_first;
    size_t m_own_begin = 0, m_own_end = 0;
};

template <typename Own, typename All>
void RowPartition::share(int width, Own&& own, All&& all) const {
    if (!split()) return;
    std::vector<double> values(m_order.size() * width, 0.0);
    for (size_t i = m_own_begin; i < m_own_end; ++i)
        own(m_order[i], &values[i * width]);
    share_values(values, width);
    for (size_t i = 0; i < m_order.size(); ++i)
        all(m_order[i], &values[i * width]);
}

}  // namespace hcrt
