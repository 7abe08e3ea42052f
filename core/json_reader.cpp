#include "core/json_reader.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <type_traits>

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

// nlohmann's own DOM builder, except that an error keeps the place where the parser met it:
// the DOM parser throws a number too large for a double (1e999) without one.
class PlacedDomParser : public nlohmann::detail::json_sax_dom_parser<nlohmann::json> {
  public:
    explicit PlacedDomParser(nlohmann::json& root)
        : nlohmann::detail::json_sax_dom_parser<nlohmann::json>(root, false) {}
    template <class Exception>
    bool parse_error(size_t position, const std::string& token, const Exception& e) {
        m_position = position;
        m_token = token;
        m_what = e.what();
        m_overflow = std::is_same_v<Exception, nlohmann::detail::out_of_range>;
        return false;
    }
    size_t m_position = 0;
    std::string m_token, m_what;
    bool m_overflow = false;
};

}  // namespace

nlohmann::json parse_json_text(const std::string& text, const std::string& file) {
    nlohmann::json root;
    PlacedDomParser parser(root);
    if (nlohmann::json::sax_parse(text, &parser)) return root;
    if (parser.m_overflow) {
        // The position is just past the number.
        const size_t end = parser.m_position;
        const size_t begin = end >= parser.m_token.size() ? end - parser.m_token.size() : 0;
        throw InputError(file, text_position(text, begin),
                         "the number " + parser.m_token + " is too large for a double");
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
