#include <array>
#include <cmath>
#include <fstream>
#include <set>
#include <sstream>
#include <string>
#include <system_error>
#include <vector>

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <puppet/annotation/Document.hpp>
#include <puppet/base/BinaryIO.hpp>
#include <puppet/image/Read.hpp>

namespace puppet::annotation {

using nlohmann::json;
using ojson = nlohmann::ordered_json;  // written in schema order (FORMAT.md)

std::string_view name(Translate t) {
    switch (t) {
        case Translate::None:
            return "none";
        case Translate::Smooth:
            return "smooth";
        case Translate::Discrete:
            return "discrete";
    }
    return "none";
}

std::string_view name(ParentKind k) {
    switch (k) {
        case ParentKind::Root:
            return "root";
        case ParentKind::Segment:
            return "segment";
        case ParentKind::Part:
            return "part";
    }
    return "root";
}

namespace {

// --- reading: every access is checked, nothing throws --------------------------------------

// The path of a value in the document, for messages ("parts[2].mask").
struct Where {
    std::string path;
    Where operator/(std::string_view key) const {
        return {path.empty() ? std::string(key) : path + "." + std::string(key)};
    }
    Where operator[](std::size_t i) const { return {path + "[" + std::to_string(i) + "]"}; }
};

tl::unexpected<Error> bad(const Where& w, const std::string& what) {
    return fail(Errc::ParseError, w.path + ": " + what);
}

const char* typeName(const json& v) {
    return v.type_name();
}

Result<const json*> member(const json& obj, const Where& w, std::string_view key, bool required) {
    const auto it = obj.find(key);
    if (it == obj.end()) {
        if (required) {
            return bad(w / key, "missing");
        }
        return static_cast<const json*>(nullptr);
    }
    return &*it;
}

Result<double> number(const json& v, const Where& w) {
    if (!v.is_number()) {
        return bad(w, std::string("expected a number, found ") + typeName(v));
    }
    const double d = v.get<double>();
    if (!std::isfinite(d)) {
        return bad(w, "not a finite number");
    }
    return d;
}

Result<int> integer(const json& v, const Where& w, long long lo, long long hi) {
    if (!v.is_number_integer()) {
        return bad(w, std::string("expected an integer, found ") + typeName(v));
    }
    long long i = 0;
    if (v.is_number_unsigned()) {
        const auto u = v.get<unsigned long long>();
        if (u > static_cast<unsigned long long>(hi)) {
            return bad(
                w, "integer out of range [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
        }
        i = static_cast<long long>(u);
    } else {
        i = v.get<long long>();
    }
    if (i < lo || i > hi) {
        return bad(w, std::to_string(i) + " is out of range [" + std::to_string(lo) + ", " +
                          std::to_string(hi) + "]");
    }
    return static_cast<int>(i);
}

Result<bool> boolean(const json& v, const Where& w) {
    if (!v.is_boolean()) {
        return bad(w, std::string("expected true or false, found ") + typeName(v));
    }
    return v.get<bool>();
}

Result<std::string> string(const json& v, const Where& w, std::size_t maxLen) {
    if (!v.is_string()) {
        return bad(w, std::string("expected a string, found ") + typeName(v));
    }
    const auto& s = v.get_ref<const std::string&>();
    if (s.size() > maxLen) {
        return bad(w, "string longer than " + std::to_string(maxLen) + " bytes");
    }
    return s;
}

Result<Dir> direction(const json& v, const Where& w) {
    auto s = string(v, w, 16);
    if (!s) {
        return tl::unexpected(s.error());
    }
    if (*s == "none") {
        return Dir::None;
    }
    if (*s == "left") {
        return Dir::Left;
    }
    if (*s == "right") {
        return Dir::Right;
    }
    return bad(w, "'" + *s + "' is not a direction (none, left, right)");
}

Result<Translate> translateFrom(const json& v, const Where& w) {
    auto s = string(v, w, 16);
    if (!s) {
        return tl::unexpected(s.error());
    }
    for (auto t : {Translate::None, Translate::Smooth, Translate::Discrete}) {
        if (*s == name(t)) {
            return t;
        }
    }
    return bad(w, "'" + *s + "' is not a translate mode (none, smooth, discrete)");
}

Result<ParentKind> parentKindFrom(const json& v, const Where& w) {
    auto s = string(v, w, 16);
    if (!s) {
        return tl::unexpected(s.error());
    }
    for (auto k : {ParentKind::Root, ParentKind::Segment, ParentKind::Part}) {
        if (*s == name(k)) {
            return k;
        }
    }
    return bad(w, "'" + *s + "' is not a parent kind (root, segment, part)");
}

// Row-major 3x3: [m00, m01, m02, m10, ...].
Result<std::array<double, 9>> matrix9(const json& v, const Where& w) {
    if (!v.is_array() || v.size() != 9) {
        return bad(w, "expected an array of 9 numbers (a row-major 3x3 matrix)");
    }
    std::array<double, 9> m{};
    for (std::size_t i = 0; i < 9; ++i) {
        auto d = number(v[i], w[i]);
        if (!d) {
            return tl::unexpected(d.error());
        }
        m[i] = *d;
    }
    return m;
}

glm::dmat3 toGlm(const std::array<double, 9>& m) {
    glm::dmat3 t(1.0);
    for (int r = 0; r < 3; ++r) {
        for (int c = 0; c < 3; ++c) {
            t[c][r] = m[static_cast<std::size_t>(r * 3 + c)];
        }
    }
    return t;
}

Result<cv::Size> size2(const json& v, const Where& w, int maxSide) {
    if (!v.is_array() || v.size() != 2) {
        return bad(w, "expected [width, height]");
    }
    auto wd = integer(v[0], w[0], 0, maxSide);
    if (!wd) {
        return tl::unexpected(wd.error());
    }
    auto ht = integer(v[1], w[1], 0, maxSide);
    if (!ht) {
        return tl::unexpected(ht.error());
    }
    return cv::Size(*wd, *ht);
}

bool plainFileName(const std::string& f) {
    return !f.empty() && f != "." && f != ".." && f.find('/') == std::string::npos &&
           f.find('\\') == std::string::npos && f.find('\0') == std::string::npos;
}

// A mask image as stored: 8-bit, one channel (values are checked by validate()).
Result<cv::Mat1b> readMask(const json& v, const Where& w, const ImageReader& read) {
    auto f = string(v, w, 255);
    if (!f) {
        return tl::unexpected(f.error());
    }
    if (!plainFileName(*f)) {
        return bad(w, "'" + *f + "' is not a plain file name in the document's folder");
    }
    auto img = read(*f);
    if (!img) {
        return fail(img.error().code, w.path + ": " + img.error().message);
    }
    if (img->depth() != CV_8U || img->channels() != 1) {
        return fail(Errc::Corrupt,
                    w.path + ": '" + *f +
                        "' must be an 8-bit single-channel (grayscale) PNG, it has " +
                        std::to_string(img->channels()) + " channel(s) of " +
                        (img->depth() == CV_8U ? "8" : "more than 8") + " bits");
    }
    return cv::Mat1b(*img);
}

Result<cv::Mat4b> readTexture(const std::string& f, const Where& w, const ImageReader& read) {
    if (!plainFileName(f)) {
        return bad(w, "'" + f + "' is not a plain file name in the document's folder");
    }
    auto img = read(f);
    if (!img) {
        return fail(img.error().code, w.path + ": " + img.error().message);
    }
    if (img->depth() != CV_8U) {
        return fail(Errc::Unsupported, w.path + ": '" + f + "' must have 8 bits per channel");
    }
    cv::Mat4b out;
    switch (img->channels()) {
        case 4:
            out = *img;
            break;
        case 3:
            cv::cvtColor(*img, out, cv::COLOR_BGR2BGRA);
            break;
        case 1:
            cv::cvtColor(*img, out, cv::COLOR_GRAY2BGRA);
            break;
        default:
            return fail(Errc::Unsupported, w.path + ": '" + f + "' has " +
                                               std::to_string(img->channels()) + " channels");
    }
    return out;
}

Result<Annotation> parseObject(const json& doc, const ImageReader& read) {
    const Where top{};
    if (!doc.is_object()) {
        return fail(Errc::ParseError,
                    std::string("the document must be a JSON object, found ") + typeName(doc));
    }
    PUPPET_TRY_ASSIGN(format, member(doc, top, "format", true));
    PUPPET_TRY_ASSIGN(formatName, string(*format, top / "format", 64));
    if (formatName != kFormatName) {
        return bad(top / "format",
                   "'" + formatName + "' is not '" + std::string(kFormatName) + "'");
    }
    PUPPET_TRY_ASSIGN(version, member(doc, top, "version", true));
    PUPPET_TRY_ASSIGN(ver, integer(*version, top / "version", 0, 1 << 30));
    if (ver > kFormatVersion) {
        return fail(Errc::Unsupported, "version " + std::to_string(ver) +
                                           " is newer than this program reads (" +
                                           std::to_string(kFormatVersion) + ")");
    }
    if (ver < 1) {
        return bad(top / "version", "must be at least 1");
    }

    Annotation a;
    PUPPET_TRY_ASSIGN(sizeV, member(doc, top, "size", true));
    PUPPET_TRY_ASSIGN(size, size2(*sizeV, top / "size", kMaxImageSide));
    PUPPET_TRY_ASSIGN(texV, member(doc, top, "texture", true));
    PUPPET_TRY_ASSIGN(texFile, string(*texV, top / "texture", 255));
    PUPPET_TRY_ASSIGN(tex, readTexture(texFile, top / "texture", read));
    if (tex.size() != size) {
        return fail(Errc::Corrupt, "texture: '" + texFile + "' is " + std::to_string(tex.cols) +
                                       "x" + std::to_string(tex.rows) + ", size says " +
                                       std::to_string(size.width) + "x" +
                                       std::to_string(size.height));
    }
    a.image = tex;
    PUPPET_TRY_ASSIGN(maskV, member(doc, top, "mask", true));
    PUPPET_TRY_ASSIGN(mask, readMask(*maskV, top / "mask", read));
    a.mask = mask;

    // joints: exactly the 16, each once, any order.
    PUPPET_TRY_ASSIGN(jointsV, member(doc, top, "joints", true));
    const Where jw = top / "joints";
    if (!jointsV->is_array()) {
        return bad(jw, "expected an array of {name, x, y}");
    }
    if (jointsV->size() != static_cast<std::size_t>(kJointCount)) {
        return bad(jw, "expected " + std::to_string(kJointCount) + " joints, found " +
                           std::to_string(jointsV->size()));
    }
    std::array<bool, kJointCount> seen{};
    for (std::size_t i = 0; i < jointsV->size(); ++i) {
        const json& jv = (*jointsV)[i];
        const Where w = jw[i];
        if (!jv.is_object()) {
            return bad(w, "expected an object {name, x, y}");
        }
        PUPPET_TRY_ASSIGN(nv, member(jv, w, "name", true));
        PUPPET_TRY_ASSIGN(n, string(*nv, w / "name", 64));
        const auto joint = jointFromName(n);
        if (!joint) {
            return bad(w / "name", "'" + n + "' is not one of the 16 joints");
        }
        const auto ji = static_cast<std::size_t>(index(*joint));
        if (seen[ji]) {
            return bad(w / "name", "joint '" + n + "' appears twice");
        }
        seen[ji] = true;
        PUPPET_TRY_ASSIGN(xv, member(jv, w, "x", true));
        PUPPET_TRY_ASSIGN(x, number(*xv, w / "x"));
        PUPPET_TRY_ASSIGN(yv, member(jv, w, "y", true));
        PUPPET_TRY_ASSIGN(y, number(*yv, w / "y"));
        a.joints[ji] = {x, y};
    }

    // segments
    PUPPET_TRY_ASSIGN(segsV, member(doc, top, "segments", false));
    if (segsV) {
        const Where sw = top / "segments";
        if (!segsV->is_array()) {
            return bad(sw, "expected an array");
        }
        if (segsV->size() > static_cast<std::size_t>(kMaxSegments)) {
            return fail(Errc::TooLarge, sw.path + ": more than " + std::to_string(kMaxSegments));
        }
        for (std::size_t i = 0; i < segsV->size(); ++i) {
            const json& sv = (*segsV)[i];
            const Where w = sw[i];
            if (!sv.is_object()) {
                return bad(w, "expected an object");
            }
            Segment s;
            PUPPET_TRY_ASSIGN(idV, member(sv, w, "id", true));
            PUPPET_TRY_ASSIGN(id, integer(*idV, w / "id", 0, 1 << 20));
            s.id = id;
            PUPPET_TRY_ASSIGN(parV, member(sv, w, "parent", true));
            PUPPET_TRY_ASSIGN(par, integer(*parV, w / "parent", -1, 1 << 20));
            s.parent = par;
            PUPPET_TRY_ASSIGN(dirV, member(sv, w, "dir", true));
            PUPPET_TRY_ASSIGN(dir, direction(*dirV, w / "dir"));
            s.dir = dir;
            PUPPET_TRY_ASSIGN(lv, member(sv, w, "label", false));
            if (lv) {
                PUPPET_TRY_ASSIGN(label, string(*lv, w / "label", kMaxLabelLength));
                s.label = label;
            }
            PUPPET_TRY_ASSIGN(axV, member(sv, w, "mirror_axis_x", false));
            if (axV && !axV->is_null()) {
                PUPPET_TRY_ASSIGN(ax, number(*axV, w / "mirror_axis_x"));
                s.mirrorAxisX = ax;
            }
            PUPPET_TRY_ASSIGN(mV, member(sv, w, "mask", true));
            PUPPET_TRY_ASSIGN(m, readMask(*mV, w / "mask", read));
            s.mask = m;
            a.segments.push_back(std::move(s));
        }
    }

    // feet
    PUPPET_TRY_ASSIGN(feetV, member(doc, top, "feet", true));
    const Where fw = top / "feet";
    if (!feetV->is_object()) {
        return bad(fw, "expected {left, right}");
    }
    for (const char* side : {"left", "right"}) {
        PUPPET_TRY_ASSIGN(fv, member(*feetV, fw, side, true));
        const Where w = fw / side;
        if (!fv->is_object()) {
            return bad(w, "expected {present, dir}");
        }
        Foot f;
        PUPPET_TRY_ASSIGN(pv, member(*fv, w, "present", true));
        PUPPET_TRY_ASSIGN(present, boolean(*pv, w / "present"));
        f.present = present;
        PUPPET_TRY_ASSIGN(dv, member(*fv, w, "dir", true));
        PUPPET_TRY_ASSIGN(dir, direction(*dv, w / "dir"));
        f.dir = dir;
        (std::string_view(side) == "left" ? a.leftFoot : a.rightFoot) = f;
    }

    // parts
    PUPPET_TRY_ASSIGN(partsV, member(doc, top, "parts", false));
    if (partsV) {
        const Where pw = top / "parts";
        if (!partsV->is_array()) {
            return bad(pw, "expected an array");
        }
        if (partsV->size() > static_cast<std::size_t>(kMaxParts)) {
            return fail(Errc::TooLarge, pw.path + ": more than " + std::to_string(kMaxParts));
        }
        for (std::size_t i = 0; i < partsV->size(); ++i) {
            const json& pv = (*partsV)[i];
            const Where w = pw[i];
            if (!pv.is_object()) {
                return bad(w, "expected an object");
            }
            Part p;
            PUPPET_TRY_ASSIGN(idV, member(pv, w, "id", true));
            PUPPET_TRY_ASSIGN(id, integer(*idV, w / "id", 0, 1 << 20));
            p.id = id;
            PUPPET_TRY_ASSIGN(parV, member(pv, w, "parent", true));
            PUPPET_TRY_ASSIGN(par, integer(*parV, w / "parent", -1, 1 << 20));
            p.parent = par;
            PUPPET_TRY_ASSIGN(pkV, member(pv, w, "parent_kind", true));
            PUPPET_TRY_ASSIGN(pk, parentKindFrom(*pkV, w / "parent_kind"));
            p.parentKind = pk;
            PUPPET_TRY_ASSIGN(lv, member(pv, w, "label", false));
            if (lv) {
                PUPPET_TRY_ASSIGN(label, string(*lv, w / "label", kMaxLabelLength));
                p.label = label;
            }
            PUPPET_TRY_ASSIGN(mV, member(pv, w, "mask", false));
            if (mV && !mV->is_null()) {
                PUPPET_TRY_ASSIGN(m, readMask(*mV, w / "mask", read));
                p.mask = m;
            }
            PUPPET_TRY_ASSIGN(tV, member(pv, w, "translate", true));
            PUPPET_TRY_ASSIGN(t, translateFrom(*tV, w / "translate"));
            p.translate = t;
            PUPPET_TRY_ASSIGN(dV, member(pv, w, "dir", true));
            PUPPET_TRY_ASSIGN(d, direction(*dV, w / "dir"));
            p.dir = d;
            PUPPET_TRY_ASSIGN(eV, member(pv, w, "enclosed", true));
            PUPPET_TRY_ASSIGN(e, boolean(*eV, w / "enclosed"));
            p.enclosed = e;
            PUPPET_TRY_ASSIGN(hV, member(pv, w, "hide_on_back", true));
            PUPPET_TRY_ASSIGN(h, boolean(*hV, w / "hide_on_back"));
            p.hideOnBack = h;
            PUPPET_TRY_ASSIGN(kl, member(pv, w, "transform_left", false));
            if (kl && !kl->is_null()) {
                PUPPET_TRY_ASSIGN(m, matrix9(*kl, w / "transform_left"));
                p.transformLeft = toGlm(m);
            }
            PUPPET_TRY_ASSIGN(kr, member(pv, w, "transform_right", false));
            if (kr && !kr->is_null()) {
                PUPPET_TRY_ASSIGN(m, matrix9(*kr, w / "transform_right"));
                p.transformRight = toGlm(m);
            }
            a.parts.push_back(std::move(p));
        }
    }

    // source (optional: a document made by hand has none)
    PUPPET_TRY_ASSIGN(srcV, member(doc, top, "source", false));
    if (srcV) {
        const Where w = top / "source";
        if (!srcV->is_object()) {
            return bad(w, "expected an object");
        }
        PUPPET_TRY_ASSIGN(iv, member(*srcV, w, "image", false));
        if (iv) {
            PUPPET_TRY_ASSIGN(img, string(*iv, w / "image", 4096));
            a.source.image = img;
        }
        PUPPET_TRY_ASSIGN(sv, member(*srcV, w, "size", false));
        if (sv) {
            PUPPET_TRY_ASSIGN(s, size2(*sv, w / "size", 1 << 16));
            a.source.imageSize = s;
        }
        PUPPET_TRY_ASSIGN(hv, member(*srcV, w, "drawing_to_image", false));
        if (hv) {
            PUPPET_TRY_ASSIGN(m, matrix9(*hv, w / "drawing_to_image"));
            for (int k = 0; k < 9; ++k) {
                a.source.drawingToImage.val[k] = m[static_cast<std::size_t>(k)];
            }
        }
    }
    return a;
}

// --- writing -------------------------------------------------------------------------------

ojson matrixJson(const glm::dmat3& t) {
    ojson m = ojson::array();
    for (int r = 0; r < 3; ++r) {
        for (int c = 0; c < 3; ++c) {
            m.push_back(t[c][r]);
        }
    }
    return m;
}

std::string segmentFile(int id) {
    return "segment_" + std::to_string(id) + ".png";
}
std::string partFile(int id) {
    return "part_" + std::to_string(id) + ".png";
}

// The PNG written beside its target, to be committed with the rest of the folder.
Result<bin::PendingFile> stagePng(const std::filesystem::path& p, const cv::Mat& img) {
    std::vector<std::uint8_t> png;
    try {
        if (!cv::imencode(".png", img, png)) {
            return fail(Errc::IoError, "cannot encode " + p.string());
        }
    } catch (const cv::Exception& e) {
        return fail(Errc::IoError, "cannot encode " + p.string() + ": " + e.what());
    }
    return bin::PendingFile::write(p, png);
}

}  // namespace

Result<Annotation> parseDocument(std::string_view text, const ImageReader& read) {
    if (text.size() > kMaxJsonBytes) {
        return fail(Errc::TooLarge, "annotations.json is " + std::to_string(text.size()) +
                                        " bytes, more than " + std::to_string(kMaxJsonBytes));
    }
    const json doc = json::parse(text.begin(), text.end(), nullptr, /*allow_exceptions=*/false);
    if (doc.is_discarded()) {
        return fail(Errc::ParseError, "annotations.json is not valid JSON");
    }
    Result<Annotation> a = fail(Errc::Internal, "unreachable");
    try {
        a = parseObject(doc, read);
    } catch (const std::exception& e) {
        // Only a bug of ours can get here (every access above is checked); report, never crash.
        return fail(Errc::Internal, std::string("annotations.json: ") + e.what());
    }
    if (!a) {
        return a;
    }
    if (auto ok = validate(*a); !ok) {
        return tl::unexpected(ok.error());
    }
    return a;
}

Result<Annotation> load(const std::filesystem::path& dir) {
    const auto jsonPath = dir / kDocumentFile;
    std::error_code ec;
    const auto bytes = std::filesystem::file_size(jsonPath, ec);
    if (ec) {
        return fail(Errc::NotFound, "cannot read " + jsonPath.string() + ": " + ec.message());
    }
    if (bytes > kMaxJsonBytes) {
        return fail(Errc::TooLarge, jsonPath.string() + " is " + std::to_string(bytes) +
                                        " bytes, more than " + std::to_string(kMaxJsonBytes));
    }
    std::ifstream in(jsonPath, std::ios::binary);
    if (!in) {
        return fail(Errc::IoError, "cannot open " + jsonPath.string());
    }
    std::ostringstream ss;
    ss << in.rdbuf();
    std::uint64_t pixelsLeft = kMaxDocumentPixels;
    const ImageReader reader = [&dir, &pixelsLeft](const std::string& file) -> Result<cv::Mat> {
        const std::uint64_t perFile = std::uint64_t{kMaxImageSide} * kMaxImageSide;
        image::DecodeLimits limits;
        limits.maxSide = kMaxImageSide;
        limits.maxPixels = std::min(perFile, pixelsLeft);
        limits.maxFileBytes = kMaxImageFileBytes;
        auto img = image::decodeImageFile(dir / file, cv::IMREAD_UNCHANGED, limits);
        if (!img) {
            if (img.error().code == Errc::TooLarge && pixelsLeft < perFile) {
                return fail(Errc::TooLarge,
                            "'" + file + "': the document's images together are more than " +
                                std::to_string(kMaxDocumentPixels / 1000000) + " megapixels");
            }
            const Errc code = img.error().code == Errc::BadImage ? Errc::Corrupt : img.error().code;
            return fail(code, "'" + file + "': " + img.error().message);
        }
        pixelsLeft -= std::min<std::uint64_t>(pixelsLeft, img->total());
        return img;
    };
    auto a = parseDocument(ss.str(), reader);
    if (!a) {
        return fail(a.error().code, jsonPath.string() + ": " + a.error().message);
    }
    return a;
}

std::string toJson(const Annotation& a, const SaveOptions& options) {
    ojson doc;
    doc["format"] = kFormatName;
    doc["version"] = kFormatVersion;
    doc["size"] = {a.image.cols, a.image.rows};
    doc["texture"] = options.textureFile;
    doc["mask"] = options.maskFile;
    ojson joints = ojson::array();
    for (int j = 0; j < kJointCount; ++j) {
        const auto& p = a.joints[static_cast<std::size_t>(j)];
        joints.push_back(
            {{"name", kJointNames[static_cast<std::size_t>(j)]}, {"x", p.x}, {"y", p.y}});
    }
    doc["joints"] = joints;
    ojson segs = ojson::array();
    for (const auto& s : a.segments) {
        ojson sj = {{"id", s.id},
                    {"parent", s.parent},
                    {"dir", name(s.dir)},
                    {"label", s.label},
                    {"mask", segmentFile(s.id)}};
        if (s.mirrorAxisX) {
            sj["mirror_axis_x"] = *s.mirrorAxisX;
        }
        segs.push_back(sj);
    }
    doc["segments"] = segs;
    doc["feet"] = {
        {"left", {{"present", a.leftFoot.present}, {"dir", name(a.leftFoot.dir)}}},
        {"right", {{"present", a.rightFoot.present}, {"dir", name(a.rightFoot.dir)}}},
    };
    ojson parts = ojson::array();
    for (const auto& p : a.parts) {
        ojson pj = {{"id", p.id},
                    {"parent", p.parent},
                    {"parent_kind", name(p.parentKind)},
                    {"label", p.label},
                    {"mask", p.mask.empty() ? ojson(nullptr) : ojson(partFile(p.id))},
                    {"translate", name(p.translate)},
                    {"dir", name(p.dir)},
                    {"enclosed", p.enclosed},
                    {"hide_on_back", p.hideOnBack}};
        if (p.transformLeft) {
            pj["transform_left"] = matrixJson(*p.transformLeft);
        }
        if (p.transformRight) {
            pj["transform_right"] = matrixJson(*p.transformRight);
        }
        parts.push_back(pj);
    }
    doc["parts"] = parts;
    ojson h = ojson::array();
    for (int k = 0; k < 9; ++k) {
        h.push_back(a.source.drawingToImage.val[k]);
    }
    doc["source"] = {{"image", a.source.image},
                     {"size", {a.source.imageSize.width, a.source.imageSize.height}},
                     {"drawing_to_image", h}};
    // Invalid UTF-8 in a label or path is replaced rather than thrown on.
    return doc.dump(2, ' ', false, ojson::error_handler_t::replace) + "\n";
}

Status save(const Annotation& a, const std::filesystem::path& dir, const SaveOptions& options) {
    if (auto ok = validate(a); !ok) {
        return fail(ok.error().code,
                    "refusing to save an invalid annotation: " + ok.error().message);
    }
    for (const auto* f : {&options.textureFile, &options.maskFile}) {
        if (!plainFileName(*f) || *f == kDocumentFile) {
            return fail(Errc::InvalidArgument, "'" + *f + "' is not a usable file name");
        }
    }
    std::error_code ec;
    std::filesystem::create_directories(dir, ec);
    if (ec) {
        return fail(Errc::IoError, "cannot create " + dir.string() + ": " + ec.message());
    }
    // Every file is written in full before any replaces the folder's old one (a full disk or a
    // bad image leaves the folder as it was); annotations.json is replaced last.
    std::vector<bin::PendingFile> staged;
    const auto stage = [&](const std::filesystem::path& p, const cv::Mat& img) -> Status {
        auto f = stagePng(p, img);
        if (!f) {
            return tl::unexpected(f.error());
        }
        staged.push_back(std::move(*f));
        return {};
    };
    if (auto ok = stage(dir / options.textureFile, a.image); !ok) {
        return ok;
    }
    if (auto ok = stage(dir / options.maskFile, a.mask); !ok) {
        return ok;
    }
    for (const auto& s : a.segments) {
        if (auto ok = stage(dir / segmentFile(s.id), s.mask); !ok) {
            return ok;
        }
    }
    for (const auto& p : a.parts) {
        if (!p.mask.empty()) {
            if (auto ok = stage(dir / partFile(p.id), p.mask); !ok) {
                return ok;
            }
        }
    }
    const std::string text = toJson(a, options);
    auto doc = bin::PendingFile::write(
        dir / kDocumentFile,
        std::span(reinterpret_cast<const std::uint8_t*>(text.data()), text.size()));
    if (!doc) {
        return tl::unexpected(doc.error());
    }
    for (auto& f : staged) {
        if (auto ok = f.commit(); !ok) {
            return ok;
        }
    }
    return doc->commit();
}

}  // namespace puppet::annotation
