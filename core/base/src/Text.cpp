#include <charconv>
#include <cmath>

#include <puppet/base/Text.hpp>

namespace puppet {

namespace {

bool blank(char c) {
    return c == ' ' || c == '\t';
}

}  // namespace

std::string_view trim(std::string_view s) {
    while (!s.empty() && (blank(s.front()) || s.front() == '\r')) {
        s.remove_prefix(1);
    }
    while (!s.empty() && (blank(s.back()) || s.back() == '\r')) {
        s.remove_suffix(1);
    }
    return s;
}

std::vector<std::string_view> fields(std::string_view line) {
    std::vector<std::string_view> out;
    std::size_t i = 0;
    while (i < line.size()) {
        while (i < line.size() && blank(line[i])) {
            ++i;
        }
        const std::size_t start = i;
        while (i < line.size() && !blank(line[i])) {
            ++i;
        }
        if (i > start) {
            out.push_back(line.substr(start, i - start));
        }
    }
    return out;
}

bool parseFinite(std::string_view s, double& value) {
    double v = 0;
    const char* end = s.data() + s.size();
    const auto [ptr, ec] = std::from_chars(s.data(), end, v);
    if (s.empty() || ec != std::errc() || ptr != end || !std::isfinite(v)) {
        return false;
    }
    value = v;
    return true;
}

bool hasToken(const char* list, std::string_view token) {
    if (list == nullptr || token.empty()) {
        return false;
    }
    std::string_view rest(list);
    while (true) {
        const std::size_t end = rest.find(' ');
        if (rest.substr(0, end) == token) {
            return true;
        }
        if (end == std::string_view::npos) {
            return false;
        }
        rest.remove_prefix(end + 1);
    }
}

std::string about(std::string_view what, std::string_view message) {
    if (what.empty() || message.find(what) != std::string_view::npos) {
        return std::string(message);
    }
    std::string out(what);
    out += ": ";
    out += message;
    return out;
}

}  // namespace puppet
