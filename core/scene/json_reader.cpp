#include "core/scene/json_reader.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <iterator>
#include <map>
#include <type_traits>

#include "core/file_read.h"

namespace hcrt {
namespace {

size_t edit_distance(std::string_view a, std::string_view b) {
    std::vector<size_t> row(b.size() + 1);
    for (size_t j = 0; j <= b.size(); ++j)
        row[j] = j;
    for (size_t i = 1; i <= a.size(); ++i) {
        size_t diagonal = row[0];
        row[0] = i;
        for (size_t j = 1; j <= b.size(); ++j) {
            const size_t up = row[j];
            const size_t cost = (a[i - 1] == b[j - 1]) ? 0 : 1;
            row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + cost});
            diagonal = up;
        }
    }
    return row[b.size()];
}

std::string number_text(double v) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.10g", v);
    return buf;
}

std::string quoted_list(std::span<const std::string_view> items) {
    std::string s;
    for (auto it = items.begin(); it != items.end(); ++it) {
        if (it != items.begin()) s += ", ";
        s += "'" + std::string(*it) + "'";
    }
    return s;
}

}  // namespace

std::string closest_match(std::string_view word, const std::vector<std::string>& candidates) {
    std::string best;
    size_t best_distance = std::max<size_t>(2, word.size() / 3) + 1;
    for (const std::string& c : candidates) {
        const size_t d = edit_distance(word, c);
        if (d < best_distance) {
            best_distance = d;
            best = c;
        }
    }
    return best;
}

namespace {

// "line L, column C" of a byte offset into text.
std::string text_position(const std::string& text, size_t byte) {
    byte = std::min(byte, text.size());
    size_t line = 1, column = 1;
    for (size_t i = 0; i < byte; ++i) {
        if (text[i] == '\n') {
            ++line;
            column = 1;
        } else {
            ++column;
        }
    }
    return "line " + std::to_string(line) + ", column " + std::to_string(column);
}

// An input iterator over the text that publishes how far the parser has read, so that the
// SAX handler below knows where each key ends (nlohmann's SAX interface gives no positions).
class CountingIterator {
  public:
    using iterator_category = std::input_iterator_tag;
    using value_type = char;
    using difference_type = std::ptrdiff_t;
    using pointer = const char*;
    using reference = const char&;

    CountingIterator(const char* p, const char* begin, size_t* read)
        : m_p(p), m_begin(begin), m_read(read) {}
    reference operator*() const { return *m_p; }
    CountingIterator& operator++() {
        ++m_p;
        *m_read = static_cast<size_t>(m_p - m_begin);
        return *this;
    }
    CountingIterator operator++(int) {
        CountingIterator old = *this;
        ++*this;
        return old;
    }
    bool operator==(const CountingIterator& o) const { return m_p == o.m_p; }
    bool operator!=(const CountingIterator& o) const { return m_p != o.m_p; }

  private:
    const char* m_p;
    const char* m_begin;
    size_t* m_read;
};

// Builds the DOM through nlohmann's public SAX interface, keeping what the DOM parser loses:
// where an error is (a number too large for a double, 1e999, comes without a place) and keys
// given twice in one object (the DOM parser keeps the last silently).
class SceneJsonBuilder : public nlohmann::json_sax<nlohmann::json> {
  public:
    using json = nlohmann::json;
    SceneJsonBuilder(json& root, const size_t* read) : m_root(root), m_read(read) {}

    bool null() override { return add(json(nullptr)); }
    bool boolean(bool v) override { return add(json(v)); }
    bool number_integer(number_integer_t v) override { return add(json(v)); }
    bool number_unsigned(number_unsigned_t v) override { return add(json(v)); }
    bool number_float(number_float_t v, const string_t&) override { return add(json(v)); }
    bool string(string_t& v) override { return add(json(v)); }
    bool binary(binary_t& v) override { return add(json::binary(v)); }
    bool start_object(std::size_t) override {
        if (!add(json::object())) return false;
        m_keys.emplace_back();
        return true;
    }
    bool key(string_t& k) override {
        auto [it, fresh] = m_keys.back().try_emplace(k, *m_read);
        if (!fresh) {
            m_duplicate = k;
            m_first = it->second;
            m_second = *m_read;
            return false;
        }
        m_key = k;
        return true;
    }
    bool end_object() override {
        m_stack.pop_back();
        m_keys.pop_back();
        return true;
    }
    bool start_array(std::size_t) override { return add(json::array()); }
    bool end_array() override {
        m_stack.pop_back();
        return true;
    }
    bool parse_error(std::size_t position, const std::string& token,
                     const nlohmann::detail::exception& e) override {
        m_position = position;
        m_token = token;
        m_what = e.what();
        m_overflow = e.id == 406;  // out_of_range.406: a number overflowing a double
        return false;
    }

    size_t m_position = 0;
    std::string m_token, m_what;
    bool m_overflow = false;
    std::string m_duplicate;  // a key given twice, ending at m_first and at m_second
    size_t m_first = 0, m_second = 0;

  private:
    // Puts `v` where the parser is; containers become the new place.
    bool add(json v) {
        const bool container = v.is_object() || v.is_array();
        json* slot = nullptr;
        if (m_stack.empty()) {
            m_root = std::move(v);
            slot = &m_root;
        } else if (m_stack.back()->is_array()) {
            m_stack.back()->push_back(std::move(v));
            slot = &m_stack.back()->back();
        } else {
            slot = &(*m_stack.back())[m_key];
            *slot = std::move(v);
        }
        if (container) m_stack.push_back(slot);
        return true;
    }

    json& m_root;
    const size_t* m_read;
    std::vector<json*> m_stack;
    std::vector<std::map<std::string, size_t>> m_keys;
    std::string m_key;
};

}  // namespace

nlohmann::json parse_json_text(const std::string& text, const std::string& file) {
    nlohmann::json root;
    size_t read = 0;
    SceneJsonBuilder parser(root, &read);
    const CountingIterator first(text.data(), text.data(), &read);
    const CountingIterator last(text.data() + text.size(), text.data(), &read);
    if (nlohmann::json::sax_parse(first, last, &parser)) return root;
    if (!parser.m_duplicate.empty()) {
        throw InputError(file, text_position(text, parser.m_second),
                         "the key '" + parser.m_duplicate + "' is given twice in one object (" +
                             text_position(text, parser.m_first) + " and " +
                             text_position(text, parser.m_second) + ")");
    }
    if (parser.m_overflow) {
        // The position is just past the number.
        const size_t end = parser.m_position;
        const size_t begin = end >= parser.m_token.size() ? end - parser.m_token.size() : 0;
        throw InputError(file, text_position(text, begin),
                         "the number " + parser.m_token + " is too large for a double");
    }
    const std::string content = describe_content(text);
    if (!content.empty() && content != "JSON text") {
        throw InputError(file, "", "not a scene file (it looks like " + content + ")");
    }
    // nlohmann's message: "[json.exception.parse_error.101] parse error at line 3, column 5:
    // syntax error while parsing ... - invalid literal; last read: 'x'". Keep the reason.
    std::string what = parser.m_what;
    const size_t colon = what.find("syntax error");
    if (colon != std::string::npos) what = what.substr(colon);
    throw InputError(file, text_position(text, parser.m_position > 0 ? parser.m_position - 1 : 0),
                     "JSON " + what);
}

void JsonReader::fail(const std::string& what) const {
    throw InputError(m_file, m_path, what);
}

std::string JsonReader::type_name() const {
    if (m_value->is_null()) return "null";
    if (m_value->is_boolean()) return "a boolean";
    if (m_value->is_number()) return "a number";
    if (m_value->is_string()) return "a string";
    if (m_value->is_array()) return "an array";
    return "an object";
}

void JsonReader::expect_object() const {
    if (!m_value->is_object()) fail("expected an object, got " + type_name());
}

bool JsonReader::has(const std::string& key) const {
    return m_value->is_object() && m_value->contains(key);
}

JsonReader JsonReader::at(const std::string& key) const {
    expect_object();
    auto it = m_value->find(key);
    if (it == m_value->end()) fail("missing required key '" + key + "'");
    return JsonReader(*it, m_file, m_path.empty() ? key : m_path + "." + key);
}

std::vector<std::string> JsonReader::keys() const {
    expect_object();
    std::vector<std::string> k;
    for (auto it = m_value->begin(); it != m_value->end(); ++it)
        k.push_back(it.key());
    return k;
}

void JsonReader::expect_keys(std::span<const std::string_view> allowed) const {
    expect_object();
    const std::vector<std::string> allowed_list(allowed.begin(), allowed.end());
    for (auto it = m_value->begin(); it != m_value->end(); ++it) {
        if (std::find(allowed.begin(), allowed.end(), it.key()) != allowed.end()) continue;
        const std::string where = m_path.empty() ? it.key() : m_path + "." + it.key();
        std::string what = "unknown key '" + it.key() + "'";
        const std::string hint = closest_match(it.key(), allowed_list);
        if (!hint.empty()) {
            what += " (did you mean '" + hint + "'?)";
        } else {
            what += " (allowed here: " + quoted_list(allowed) + ")";
        }
        throw InputError(m_file, where, what);
    }
}

size_t JsonReader::size() const {
    if (!m_value->is_array()) fail("expected an array, got " + type_name());
    return m_value->size();
}

JsonReader JsonReader::operator[](size_t i) const {
    return JsonReader((*m_value)[i], m_file, m_path + "[" + std::to_string(i) + "]");
}

double JsonReader::number() const {
    if (!m_value->is_number()) fail("expected a number, got " + type_name());
    const double v = m_value->get<double>();
    if (!std::isfinite(v)) fail("the number is not finite");
    return v;
}

double JsonReader::number(double lo, double hi) const {
    const double v = number();
    if (v < lo || v > hi) {
        fail(number_text(v) + " is out of range (" + number_text(lo) + " to " + number_text(hi) +
             ")");
    }
    return v;
}

int64_t JsonReader::integer(int64_t lo, int64_t hi) const {
    if (!m_value->is_number()) fail("expected an integer, got " + type_name());
    const double d = m_value->get<double>();
    if (!std::isfinite(d)) fail("the number is not finite");
    if (!m_value->is_number_integer() && d != std::floor(d)) {
        fail("expected an integer, got " + number_text(d));
    }
    if (d < static_cast<double>(lo) || d > static_cast<double>(hi)) {
        fail(number_text(d) + " is out of range (" + std::to_string(lo) + " to " +
             std::to_string(hi) + ")");
    }
    return m_value->is_number_integer() ? m_value->get<int64_t>() : static_cast<int64_t>(d);
}

bool JsonReader::boolean() const {
    if (!m_value->is_boolean()) fail("expected true or false, got " + type_name());
    return m_value->get<bool>();
}

std::string JsonReader::string() const {
    if (!m_value->is_string()) fail("expected a string, got " + type_name());
    return m_value->get<std::string>();
}

std::string JsonReader::choice(std::span<const std::string_view> choices) const {
    const std::string s = string();
    if (std::find(choices.begin(), choices.end(), s) != choices.end()) return s;
    const std::string hint =
        closest_match(s, std::vector<std::string>(choices.begin(), choices.end()));
    fail("'" + s + "' is not one of " + quoted_list(choices) +
         (hint.empty() ? std::string() : " (did you mean '" + hint + "'?)"));
}

Vec3 JsonReader::vec3() const {
    if (size() != 3) fail("expected 3 numbers, got " + std::to_string(m_value->size()));
    return Vec3((*this)[0].number(), (*this)[1].number(), (*this)[2].number());
}

Vec3 JsonReader::unit_interval_rgb() const {
    if (size() != 3)
        fail("expected 3 numbers (red, green, blue), got " + std::to_string(m_value->size()));
    return Vec3((*this)[0].number(0, 1), (*this)[1].number(0, 1), (*this)[2].number(0, 1));
}

Vec3 JsonReader::non_negative_rgb() const {
    if (size() != 3)
        fail("expected 3 numbers (red, green, blue), got " + std::to_string(m_value->size()));
    const double big = 1e30;
    return Vec3((*this)[0].number(0, big), (*this)[1].number(0, big), (*this)[2].number(0, big));
}

double JsonReader::number_or(const std::string& key, double fallback) const {
    return has(key) ? at(key).number() : fallback;
}

double JsonReader::number_or(const std::string& key, double fallback, double lo, double hi) const {
    return has(key) ? at(key).number(lo, hi) : fallback;
}

int64_t JsonReader::integer_or(const std::string& key, int64_t fallback, int64_t lo,
                               int64_t hi) const {
    return has(key) ? at(key).integer(lo, hi) : fallback;
}

bool JsonReader::boolean_or(const std::string& key, bool fallback) const {
    return has(key) ? at(key).boolean() : fallback;
}

std::string JsonReader::string_or(const std::string& key, const std::string& fallback) const {
    return has(key) ? at(key).string() : fallback;
}

}  // namespace hcrt
