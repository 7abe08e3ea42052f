#pragma once
// A path-tracking reader over nlohmann::json for scene files.
//
// Every value carries its JSON path (`objects[3].vertices[2]`) so that any complaint about it
// becomes one InputError naming the file and the path. Getters check types, finiteness and
// ranges; `expect_keys` rejects unknown keys with a "did you mean" hint.

#include <cstdint>
#include <initializer_list>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/error.h"
#include "core/math.h"

namespace hcrt {

// The closest candidate to `word` by edit distance, or "" if none is close.
std::string closest_match(std::string_view word, const std::vector<std::string>& candidates);

// Parses JSON text; syntax errors become InputErrors with line and column.
nlohmann::json parse_json_text(const std::string& text, const std::string& file);

class JsonReader {
  public:
    JsonReader(const nlohmann::json& value, std::string file, std::string path = {})
        : m_value(&value), m_file(std::move(file)), m_path(std::move(path)) {}

    const std::string& path() const { return m_path; }
    const std::string& file() const { return m_file; }
    const nlohmann::json& raw() const { return *m_value; }

    [[noreturn]] void fail(const std::string& what) const;

    bool is_object() const { return m_value->is_object(); }
    bool is_array() const { return m_value->is_array(); }
    bool is_number() const { return m_value->is_number(); }
    bool is_string() const { return m_value->is_string(); }

    // Objects.
    void expect_object() const;
    bool has(const std::string& key) const;
    JsonReader at(const std::string& key) const;  // a required key
    // Rejects any key not in `allowed`, naming the closest allowed one.
    void expect_keys(std::span<const std::string_view> allowed) const;
    void expect_keys(std::initializer_list<std::string_view> allowed) const {
        expect_keys(std::span<const std::string_view>(allowed.begin(), allowed.size()));
    }
    std::vector<std::string> keys() const;

    // Arrays.
    size_t size() const;  // the array's length; fails if not an array
    JsonReader operator[](size_t i) const;

    // Scalars.
    double number() const;
    double number(double lo, double hi) const;  // within [lo, hi]
    int64_t integer(int64_t lo, int64_t hi) const;
    bool boolean() const;
    std::string string() const;
    // One of `choices`, with a hint when it is not.
    std::string choice(std::span<const std::string_view> choices) const;
    std::string choice(std::initializer_list<std::string_view> choices) const {
        return choice(std::span<const std::string_view>(choices.begin(), choices.size()));
    }
    Vec3 vec3() const;
    Vec3 unit_interval_rgb() const;  // three numbers in [0, 1]
    Vec3 non_negative_rgb() const;

    // Optional members with defaults.
    double number_or(const std::string& key, double fallback) const;
    double number_or(const std::string& key, double fallback, double lo, double hi) const;
    int64_t integer_or(const std::string& key, int64_t fallback, int64_t lo, int64_t hi) const;
    bool boolean_or(const std::string& key, bool fallback) const;
    std::string string_or(const std::string& key, const std::string& fallback) const;

  private:
    std::string type_name() const;
    const nlohmann::json* m_value;
    std::string m_file;
    std::string m_path;
};

}  // namespace hcrt
