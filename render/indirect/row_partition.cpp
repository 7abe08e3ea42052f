#include "render/indirect/row_partition.h"

#include <algorithm>
#include <limits>

#include "core/check.h"

namespace hcrt {

RowPartition::RowPartition(size_t rows, const RowSplit& split)
    : m_parts(std::max(split.parts, 1)), m_split(split) {
    HCRT_CHECK(m_parts == 1 || (split.share && split.part >= 0 && split.part < m_parts));
    HCRT_CHECK_LT(rows, size_t{std::numeric_limits<uint32_t>::max()});
    m_order.reserve(rows);
    m_part_first.assign(m_parts + 1, 0);
    for (int p = 0; p < m_parts; ++p) {
        m_part_first[p] = m_order.size();
        for (size_t run = size_t(p) * kPartRun; run < rows; run += size_t(m_parts) * kPartRun) {
            for (size_t row = run; row < std::min(run + kPartRun, rows); ++row)
                m_order.push_back(static_cast<uint32_t>(row));
        }
    }
    m_part_first[m_parts] = m_order.size();
    const int own = m_parts > 1 ? split.part : 0;
    m_own_begin = m_part_first[own];
    m_own_end = m_part_first[own + 1];
}

size_t RowPartition::sum(size_t value) const {
    if (!split()) return value;
    std::vector<double> values(m_parts, 0.0);
    values[m_split.part] = double(value);
    m_split.share(values, std::vector<int>(m_parts, 1));
    size_t total = 0;
    for (const double v : values)
        total += static_cast<size_t>(v);
    return total;
}

void RowPartition::share_values(std::vector<double>& values, int width) const {
    HCRT_CHECK_LT(values.size(), size_t{std::numeric_limits<int>::max()});
    std::vector<int> counts(m_parts);
    for (int p = 0; p < m_parts; ++p)
        counts[p] = static_cast<int>((m_part_first[p + 1] - m_part_first[p]) * width);
    m_split.share(values, counts);
}

}  // namespace hcrt
