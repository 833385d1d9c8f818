#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numbers>
#include <system_error>
#include <utility>

#include <puppet/base/BinaryIO.hpp>
#include <puppet/motion/Bvh.hpp>

namespace puppet::motion {

namespace {

constexpr std::array<std::string_view, 6> kChannelNames = {
    "Xposition", "Yposition", "Zposition", "Xrotation", "Yrotation", "Zrotation",
};

constexpr char lower(char c) {
    return c >= 'A' && c <= 'Z' ? static_cast<char>(c - 'A' + 'a') : c;
}

bool iequals(std::string_view a, std::string_view b) {
    if (a.size() != b.size()) {
        return false;
    }
    for (std::size_t i = 0; i < a.size(); ++i) {
        if (lower(a[i]) != lower(b[i])) {
            return false;
        }
    }
    return true;
}

bool istartsWith(std::string_view s, std::string_view prefix) {
    return s.size() >= prefix.size() && iequals(s.substr(0, prefix.size()), prefix);
}

constexpr bool isBlank(char c) {
    return c == ' ' || c == '\t' || c == '\r' || c == '\f' || c == '\v';
}
constexpr bool isSpace(char c) {
    return isBlank(c) || c == '\n';
}

// A token as it may be shown in an error: printable, at most 40 characters.
std::string shown(std::string_view token) {
    if (token.empty()) {
        return "the end of the file";
    }
    std::string out = "'";
    for (std::size_t i = 0; i < token.size() && i < 40; ++i) {
        const auto c = static_cast<unsigned char>(token[i]);
        if (c >= 0x20 && c < 0x7f) {
            out += static_cast<char>(c);
        } else {
            char hex[8];
            std::snprintf(hex, sizeof hex, "\\x%02x", c);
            out += hex;
        }
    }
    if (token.size() > 40) {
        out += "...";
    }
    return out + "'";
}

// Parses one number token; false if it is not a finite number.
bool parseNumber(std::string_view token, double& value) {
    const char* first = token.data();
    const char* last = first + token.size();
    if (first != last && *first == '+') {
        ++first;
        if (first != last && (*first == '-' || *first == '+')) {
            return false;
        }
    }
    if (first == last) {
        return false;
    }
    const auto [ptr, ec] = std::from_chars(first, last, value);
    return ec == std::errc() && ptr == last && std::isfinite(value);
}

bool parseCount(std::string_view token, std::uint64_t& value) {
    const char* first = token.data();
    const char* last = first + token.size();
    if (first != last && *first == '+') {
        ++first;
    }
    if (first == last) {
        return false;
    }
    const auto [ptr, ec] = std::from_chars(first, last, value);
    return ec == std::errc() && ptr == last;
}

class Parser {
public:
    Parser(std::string_view text, const BvhLimits& limits) : text_(text), limits_(limits) {}

    Result<Bvh> run();

private:
    struct Token {
        std::string_view text;
        std::uint32_t line = 0;
    };

    // Next whitespace-separated token, crossing lines; empty at the end of the text.
    Token next() {
        while (pos_ < text_.size() && isSpace(text_[pos_])) {
            if (text_[pos_] == '\n') {
                ++line_;
            }
            ++pos_;
        }
        const std::size_t start = pos_;
        while (pos_ < text_.size() && !isSpace(text_[pos_])) {
            ++pos_;
        }
        return {text_.substr(start, pos_ - start), line_};
    }
    // The rest of the current line, trimmed (joint names may contain spaces).
    std::string_view restOfLine() {
        while (pos_ < text_.size() && isBlank(text_[pos_])) {
            ++pos_;
        }
        const std::size_t start = pos_;
        while (pos_ < text_.size() && text_[pos_] != '\n') {
            ++pos_;
        }
        std::string_view s = text_.substr(start, pos_ - start);
        while (!s.empty() && isBlank(s.back())) {
            s.remove_suffix(1);
        }
        return s;
    }

    tl::unexpected<Error> error(std::uint32_t line, const std::string& what) const {
        return fail(Errc::ParseError, "line " + std::to_string(line) + ": " + what);
    }
    tl::unexpected<Error> expected(const Token& t, const std::string& what) const {
        return error(t.line, "expected " + what + ", got " + shown(t.text));
    }
    tl::unexpected<Error> tooLarge(std::uint32_t line, const std::string& what) const {
        return fail(Errc::TooLarge, "line " + std::to_string(line) + ": " + what);
    }

    Status hierarchy();
    Status openNode(std::string_view name, bool endSite, std::uint32_t line);
    Status header();
    Status frames();
    Status number(double& value, const std::string& what);
    void decidePositionSemantics();

    std::string_view text_;
    BvhLimits limits_;
    std::size_t pos_ = 0;
    std::uint32_t line_ = 1;
    Bvh bvh_;
    std::vector<int> open_;  // nodes whose '}' is pending, innermost last
    std::vector<bool> hasOffset_;
    std::vector<bool> hasChannels_;  // a CHANNELS line was read (CHANNELS 0 included)
    std::uint32_t joints_ = 0;
    std::uint32_t endSites_ = 0;
    std::uint32_t framesLine_ = 0;
};

Status Parser::number(double& value, const std::string& what) {
    const Token t = next();
    if (!parseNumber(t.text, value)) {
        return expected(t, "a finite number for " + what);
    }
    return {};
}

Status Parser::openNode(std::string_view name, bool endSite, std::uint32_t line) {
    if (endSite ? endSites_ >= limits_.maxJoints : joints_ >= limits_.maxJoints) {
        return tooLarge(line, "more than " + std::to_string(limits_.maxJoints) +
                                  (endSite ? " End Sites" : " joints"));
    }
    if (open_.size() >= limits_.maxDepth) {
        return tooLarge(line, "joints nested deeper than " + std::to_string(limits_.maxDepth));
    }
    bool braceSeen = false;
    if (!endSite) {
        if (name.ends_with('{')) {  // "JOINT Hips {" on one line
            braceSeen = true;
            name.remove_suffix(1);
            while (!name.empty() && isBlank(name.back())) {
                name.remove_suffix(1);
            }
        }
        if (name.empty()) {
            return error(line, "expected a joint name after " +
                                   std::string(open_.empty() ? "ROOT" : "JOINT"));
        }
    }
    BvhNode node;
    node.parent = open_.empty() ? -1 : open_.back();
    node.endSite = endSite;
    node.line = line;
    node.name = endSite ? bvh_.nodes[static_cast<std::size_t>(node.parent)].name + "_End"
                        : std::string(name);
    bvh_.nodes.push_back(std::move(node));
    hasOffset_.push_back(false);
    hasChannels_.push_back(false);
    (endSite ? endSites_ : joints_)++;
    open_.push_back(static_cast<int>(bvh_.nodes.size() - 1));
    if (!braceSeen) {
        const Token brace = next();
        if (brace.text != "{") {
            return expected(brace,
                            "'{' to open " + (endSite ? std::string("the End Site")
                                                      : "joint '" + bvh_.nodes.back().name + "'"));
        }
    }
    return {};
}

Status Parser::hierarchy() {
    const Token h = next();
    if (!iequals(h.text, "HIERARCHY")) {
        return expected(h, "HIERARCHY (a BVH file starts with it)");
    }
    const Token root = next();
    if (!iequals(root.text, "ROOT")) {
        return expected(root, "ROOT");
    }
    if (auto s = openNode(restOfLine(), false, root.line); !s) {
        return s;
    }
    while (!open_.empty()) {
        const int current = open_.back();
        BvhNode& node = bvh_.nodes[static_cast<std::size_t>(current)];
        const std::string where =
            node.endSite
                ? "the End Site of '" + bvh_.nodes[static_cast<std::size_t>(node.parent)].name + "'"
                : "joint '" + node.name + "'";
        const Token t = next();
        if (iequals(t.text, "OFFSET")) {
            if (hasOffset_[static_cast<std::size_t>(current)]) {
                return error(t.line, "a second OFFSET in " + where);
            }
            for (int a = 0; a < 3; ++a) {
                double v = 0;
                if (auto s = number(v, "OFFSET in " + where); !s) {
                    return s;
                }
                node.offset[a] = v;
            }
            hasOffset_[static_cast<std::size_t>(current)] = true;
        } else if (iequals(t.text, "CHANNELS")) {
            if (node.endSite) {
                return error(t.line, "an End Site has no CHANNELS");
            }
            if (hasChannels_[static_cast<std::size_t>(current)]) {
                return error(t.line, "a second CHANNELS line in " + where);
            }
            hasChannels_[static_cast<std::size_t>(current)] = true;
            const Token count = next();
            std::uint64_t n = 0;
            if (!parseCount(count.text, n) || n > 6) {
                return expected(count, "a channel count from 0 to 6");
            }
            if (bvh_.channelCount + n > limits_.maxChannels) {
                return tooLarge(count.line, "more than " + std::to_string(limits_.maxChannels) +
                                                " channels per frame");
            }
            node.firstChannel = bvh_.channelCount;
            for (std::uint64_t i = 0; i < n; ++i) {
                const Token c = next();
                int found = -1;
                for (int k = 0; k < 6; ++k) {
                    if (iequals(c.text, kChannelNames[static_cast<std::size_t>(k)])) {
                        found = k;
                    }
                }
                if (found < 0) {
                    return expected(c, "channel " + std::to_string(i + 1) + " of " +
                                           std::to_string(n) + " of " + where +
                                           " (Xposition, Yposition, Zposition, Xrotation, "
                                           "Yrotation or Zrotation)");
                }
                const auto ch = static_cast<Channel>(found);
                for (std::size_t k = 0; k < i; ++k) {
                    if (node.channels[k] == ch) {
                        return error(
                            c.line,
                            "channel " +
                                std::string(kChannelNames[static_cast<std::size_t>(found)]) +
                                " listed twice in " + where);
                    }
                }
                node.channels[static_cast<std::size_t>(i)] = ch;
            }
            node.channelCount = static_cast<std::uint8_t>(n);
            bvh_.channelCount += static_cast<std::uint32_t>(n);
        } else if (iequals(t.text, "JOINT")) {
            if (node.endSite) {
                return error(t.line, "an End Site cannot contain a JOINT (expected OFFSET or '}')");
            }
            if (auto s = openNode(restOfLine(), false, t.line); !s) {
                return s;
            }
        } else if (iequals(t.text, "End") || iequals(t.text, "EndSite")) {
            if (node.endSite) {
                return error(t.line, "an End Site cannot contain another End Site");
            }
            if (iequals(t.text, "End")) {
                const Token site = next();
                if (!iequals(site.text, "Site")) {
                    return expected(site, "'Site' after 'End'");
                }
            }
            if (auto s = openNode({}, true, t.line); !s) {
                return s;
            }
        } else if (t.text == "}") {
            if (!hasOffset_[static_cast<std::size_t>(current)]) {
                return error(t.line, where + " (line " + std::to_string(node.line) +
                                         ") closes without an OFFSET");
            }
            open_.pop_back();
        } else if (iequals(t.text, "ROOT")) {
            return error(t.line, "a second ROOT inside " + where +
                                     ": expected '}' first (one skeleton per file)");
        } else if (t.text.empty()) {
            return error(t.line, "the file ends inside " + where + " (opened at line " +
                                     std::to_string(node.line) + "): expected '}'");
        } else {
            return expected(t, node.endSite
                                   ? "OFFSET or '}' in " + where
                                   : "OFFSET, CHANNELS, JOINT, End Site or '}' in " + where);
        }
    }
    return {};
}

Status Parser::header() {
    const Token m = next();
    if (iequals(m.text, "ROOT")) {
        return error(m.line, "a second ROOT: only one skeleton per file is supported");
    }
    if (!iequals(m.text, "MOTION")) {
        return expected(m, "MOTION after the hierarchy");
    }
    if (bvh_.channelCount == 0) {
        return error(m.line, "the hierarchy declares no channels, so there is no motion");
    }
    // "Frames: N", also written "Frames:N" or "Frames : N".
    Token t = next();
    if (!istartsWith(t.text, "Frames")) {
        return expected(t, "'Frames:'");
    }
    framesLine_ = t.line;
    std::string_view rest = t.text.substr(6);
    if (rest.empty()) {
        t = next();
        rest = t.text;
    }
    if (rest.starts_with(':')) {
        rest.remove_prefix(1);
    } else {
        return expected(t, "':' after 'Frames'");
    }
    if (rest.empty()) {
        t = next();
        rest = t.text;
    }
    std::uint64_t frames = 0;
    if (!parseCount(rest, frames)) {
        return expected({rest, t.line}, "a frame count after 'Frames:'");
    }
    if (frames == 0) {
        return error(t.line, "Frames: 0, a clip needs at least one frame");
    }
    if (frames > limits_.maxFrames) {
        return tooLarge(t.line, "Frames: " + std::to_string(frames) + " exceeds the limit of " +
                                    std::to_string(limits_.maxFrames) + " frames");
    }
    const std::uint64_t values = frames * bvh_.channelCount;
    if (values > limits_.maxValues) {
        return tooLarge(t.line, "Frames: " + std::to_string(frames) + " x " +
                                    std::to_string(bvh_.channelCount) +
                                    " channels exceeds the limit of " +
                                    std::to_string(limits_.maxValues) + " values");
    }
    // "Frame Time: t", also "Frame Time:t".
    t = next();
    if (!iequals(t.text, "Frame")) {
        return expected(t, "'Frame Time:'");
    }
    t = next();
    if (!istartsWith(t.text, "Time")) {
        return expected(t, "'Time:' after 'Frame'");
    }
    rest = t.text.substr(4);
    if (rest.empty()) {
        t = next();
        rest = t.text;
    }
    if (!rest.starts_with(':')) {
        return expected(t, "':' after 'Frame Time'");
    }
    rest.remove_prefix(1);
    if (rest.empty()) {
        t = next();
        rest = t.text;
    }
    double frameTime = 0;
    if (!parseNumber(rest, frameTime) || !(frameTime >= kMinFrameTime) ||
        !(frameTime <= kMaxFrameTime)) {
        return expected({rest, t.line}, "a frame time of 0.0001 to 10 seconds after 'Frame Time:'");
    }
    // Each value takes at least two bytes ("0 "), so a count the rest of the text cannot hold
    // is refused before anything is reserved.
    const std::uint64_t left = text_.size() - pos_;
    if (values > left / 2 + 1) {
        return error(framesLine_, "Frames: " + std::to_string(frames) + " needs " +
                                      std::to_string(values) + " values but only " +
                                      std::to_string(left) +
                                      " bytes follow (truncated file or wrong frame count)");
    }
    bvh_.frameCount = static_cast<std::uint32_t>(frames);
    bvh_.frameTime = frameTime;
    return {};
}

Status Parser::frames() {
    const std::uint32_t channels = bvh_.channelCount;
    bvh_.motion.resize(std::size_t{bvh_.frameCount} * channels);
    double* out = bvh_.motion.data();
    const char* p = text_.data() + pos_;
    const char* const end = text_.data() + text_.size();
    // The rest of the Frame Time line must be empty.
    while (p < end && isBlank(*p)) {
        ++p;
    }
    if (p < end && *p != '\n') {
        const char* q = p;
        while (q < end && !isSpace(*q)) {
            ++q;
        }
        return expected({std::string_view(p, static_cast<std::size_t>(q - p)), line_},
                        "the end of the 'Frame Time:' line");
    }
    for (std::uint32_t f = 0; f < bvh_.frameCount; ++f) {
        // Skip to the next non-empty line.
        for (;;) {
            while (p < end && isBlank(*p)) {
                ++p;
            }
            if (p < end && *p == '\n') {
                ++line_;
                ++p;
                continue;
            }
            break;
        }
        if (p == end) {
            return error(line_, "the file ends after " + std::to_string(f) + " of the " +
                                    std::to_string(bvh_.frameCount) +
                                    " frames that Frames: (line " + std::to_string(framesLine_) +
                                    ") declares");
        }
        std::uint32_t k = 0;
        while (p < end && *p != '\n') {
            const char* q = p;
            while (q < end && !isSpace(*q)) {
                ++q;
            }
            const std::string_view token(p, static_cast<std::size_t>(q - p));
            if (k == channels) {
                return error(line_, "frame " + std::to_string(f + 1) + " has more than the " +
                                        std::to_string(channels) +
                                        " values the hierarchy's channels need");
            }
            if (!parseNumber(token, out[k])) {
                return expected({token, line_}, "a finite number (value " + std::to_string(k + 1) +
                                                    " of frame " + std::to_string(f + 1) + ")");
            }
            ++k;
            p = q;
            while (p < end && isBlank(*p)) {
                ++p;
            }
        }
        if (k != channels) {
            return error(line_, "frame " + std::to_string(f + 1) + " has " + std::to_string(k) +
                                    " values, expected " + std::to_string(channels));
        }
        out += channels;
    }
    // Nothing but whitespace may follow the last frame.
    while (p < end && isSpace(*p)) {
        if (*p == '\n') {
            ++line_;
        }
        ++p;
    }
    if (p != end) {
        return error(line_, "unexpected data after the last of the " +
                                std::to_string(bvh_.frameCount) + " frames that Frames: (line " +
                                std::to_string(framesLine_) + ") declares");
    }
    pos_ = text_.size();
    return {};
}

void Parser::decidePositionSemantics() {
    const auto first = bvh_.frame(0);
    for (auto& node : bvh_.nodes) {
        if (node.parent < 0) {
            node.positionReplacesOffset = true;
            continue;
        }
        double toOffset = 0;
        double toZero = 0;
        for (std::size_t k = 0; k < node.channelCount; ++k) {
            const Channel c = node.channels[k];
            if (!isRotation(c)) {
                const double v = first[node.firstChannel + k];
                toOffset += std::abs(v - node.offset[axisOf(c)]);
                toZero += std::abs(v);
            }
        }
        node.positionReplacesOffset = toOffset < toZero;
    }
}

Result<Bvh> Parser::run() {
    if (text_.size() > limits_.maxBytes) {
        return fail(Errc::TooLarge, "a BVH text of " + std::to_string(text_.size()) +
                                        " bytes exceeds the limit of " +
                                        std::to_string(limits_.maxBytes));
    }
    if (text_.size() >= 3 && text_.substr(0, 3) == "\xEF\xBB\xBF") {  // UTF-8 byte order mark
        pos_ = 3;
    }
    if (auto s = hierarchy(); !s) {
        return tl::unexpected(s.error());
    }
    if (auto s = header(); !s) {
        return tl::unexpected(s.error());
    }
    if (auto s = frames(); !s) {
        return tl::unexpected(s.error());
    }
    decidePositionSemantics();
    return std::move(bvh_);
}

void appendNumber(std::string& out, double v, int precision) {
    char buf[64];
    if (v == 0) {
        v = 0;  // no "-0"
    }
    const auto [ptr, ec] =
        std::to_chars(buf, buf + sizeof buf, v, std::chars_format::general, precision);
    out.append(buf, ec == std::errc() ? ptr : buf);
}

}  // namespace

std::string_view name(Channel c) {
    return kChannelNames[static_cast<std::size_t>(c)];
}

int Bvh::jointCount() const {
    return static_cast<int>(
        std::count_if(nodes.begin(), nodes.end(), [](const BvhNode& n) { return !n.endSite; }));
}

int Bvh::endSiteCount() const {
    return static_cast<int>(nodes.size()) - jointCount();
}

int Bvh::find(std::string_view jointName) const {
    for (std::size_t i = 0; i < nodes.size(); ++i) {
        if (!nodes[i].endSite && nodes[i].name == jointName) {
            return static_cast<int>(i);
        }
    }
    return -1;
}

Result<Bvh> parseBvh(std::string_view text, const BvhLimits& limits) {
    return Parser(text, limits).run();
}

Result<Bvh> loadBvh(const std::filesystem::path& path, const BvhLimits& limits) {
    auto bytes = bin::readFile(path, limits.maxBytes);
    if (!bytes) {
        return tl::unexpected(bytes.error());
    }
    const std::string_view text(reinterpret_cast<const char*>(bytes->data()), bytes->size());
    return parseBvh(text, limits);
}

std::string writeBvh(const Bvh& bvh, int precision) {
    std::vector<std::vector<int>> children(bvh.nodes.size());
    for (std::size_t i = 1; i < bvh.nodes.size(); ++i) {
        children[static_cast<std::size_t>(bvh.nodes[i].parent)].push_back(static_cast<int>(i));
    }
    std::string out = "HIERARCHY\n";
    // Iterative depth-first walk: (node, next child to write).
    std::vector<std::pair<int, std::size_t>> stack;
    auto open = [&](int i) {
        const BvhNode& n = bvh.nodes[static_cast<std::size_t>(i)];
        const std::string indent(stack.size(), '\t');
        out += indent +
               (n.endSite ? std::string("End Site") : (n.parent < 0 ? "ROOT " : "JOINT ") + n.name);
        out += "\n" + indent + "{\n" + indent + "\tOFFSET";
        for (int a = 0; a < 3; ++a) {
            out += ' ';
            appendNumber(out, n.offset[a], precision);
        }
        out += '\n';
        if (!n.endSite) {
            out += indent + "\tCHANNELS " + std::to_string(n.channelCount);
            for (std::size_t k = 0; k < n.channelCount; ++k) {
                out += ' ';
                out += name(n.channels[k]);
            }
            out += '\n';
        }
        stack.emplace_back(i, 0);
    };
    if (!bvh.nodes.empty()) {
        open(0);
    }
    while (!stack.empty()) {
        auto& [node, nextChild] = stack.back();
        const auto& kids = children[static_cast<std::size_t>(node)];
        if (nextChild < kids.size()) {
            const int child = kids[nextChild++];
            open(child);
        } else {
            stack.pop_back();
            out += std::string(stack.size(), '\t') + "}\n";
        }
    }
    out += "MOTION\nFrames: " + std::to_string(bvh.frameCount) + "\nFrame Time: ";
    appendNumber(out, bvh.frameTime, 9);
    out += '\n';
    for (std::uint32_t f = 0; f < bvh.frameCount; ++f) {
        const auto values = bvh.frame(f);
        for (std::size_t k = 0; k < values.size(); ++k) {
            if (k > 0) {
                out += ' ';
            }
            appendNumber(out, values[k], precision);
        }
        out += '\n';
    }
    return out;
}

Status saveBvh(const Bvh& bvh, const std::filesystem::path& path) {
    const std::string text = writeBvh(bvh);
    return bin::writeFile(
        path, std::span<const std::uint8_t>(reinterpret_cast<const std::uint8_t*>(text.data()),
                                            text.size()));
}

glm::dmat3 axisRotation(int axis, double degrees) {
    const double r = degrees * (std::numbers::pi / 180.0);
    const double c = std::cos(r);
    const double s = std::sin(r);
    // glm matrices are built column by column.
    switch (axis) {
        case 0:
            return glm::dmat3(1, 0, 0, 0, c, s, 0, -s, c);
        case 1:
            return glm::dmat3(c, 0, -s, 0, 1, 0, s, 0, c);
        default:
            return glm::dmat3(c, s, 0, -s, c, 0, 0, 0, 1);
    }
}

namespace {

void pose(const Bvh& bvh, const double* values, std::span<glm::dvec3> positions,
          std::span<glm::dmat3> orientations) {
    for (std::size_t i = 0; i < bvh.nodes.size(); ++i) {
        const BvhNode& n = bvh.nodes[i];
        glm::dvec3 t = n.offset;
        glm::dmat3 r(1.0);
        for (std::size_t k = 0; k < n.channelCount; ++k) {
            const double v = values[n.firstChannel + k];
            const Channel c = n.channels[k];
            if (isRotation(c)) {
                r = r * axisRotation(axisOf(c), v);
            } else if (n.positionReplacesOffset) {
                t[axisOf(c)] = v;
            } else {
                t[axisOf(c)] += v;
            }
        }
        if (n.parent < 0) {
            positions[i] = t;
            orientations[i] = r;
        } else {
            const auto p = static_cast<std::size_t>(n.parent);
            positions[i] = positions[p] + orientations[p] * t;
            orientations[i] = orientations[p] * r;
        }
    }
}

}  // namespace

void forwardKinematics(const Bvh& bvh, std::uint32_t frame, std::span<glm::dvec3> positions,
                       std::span<glm::dmat3> orientations) {
    pose(bvh, bvh.frame(frame).data(), positions, orientations);
}

void restPose(const Bvh& bvh, std::span<glm::dvec3> positions) {
    // Orientations are all identity in the rest pose, so positions are sums of offsets.
    for (std::size_t i = 0; i < bvh.nodes.size(); ++i) {
        const BvhNode& n = bvh.nodes[i];
        positions[i] =
            n.parent < 0 ? n.offset : positions[static_cast<std::size_t>(n.parent)] + n.offset;
    }
}

}  // namespace puppet::motion
