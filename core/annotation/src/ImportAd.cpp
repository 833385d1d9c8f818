#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <string>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <yaml-cpp/yaml.h>

#include <puppet/annotation/Cues.hpp>
#include <puppet/annotation/Document.hpp>
#include <puppet/annotation/ImportAd.hpp>
#include <puppet/image/MaskOps.hpp>
#include <puppet/image/Read.hpp>

namespace puppet::annotation {
namespace {

std::string joinNames(const std::vector<std::string>& v, std::size_t max = 8) {
    std::string s;
    for (std::size_t i = 0; i < v.size() && i < max; ++i) {
        s += (i ? ", " : "") + v[i];
    }
    if (v.size() > max) {
        s += ", ... (" + std::to_string(v.size()) + " in all)";
    }
    return s;
}

Result<cv::Mat> readImage(const std::filesystem::path& p, int flags) {
    image::DecodeLimits limits;  // (a brace list once put the byte limit in maxPixels)
    limits.maxSide = kMaxImageSide;
    limits.maxPixels = std::uint64_t{kMaxImageSide} * kMaxImageSide;
    limits.maxFileBytes = kMaxImageFileBytes;
    auto img = image::decodeImageFile(p, flags, limits);
    if (!img && img.error().code == Errc::BadImage) {
        return fail(Errc::Corrupt, img.error().message);
    }
    return img;
}

struct Cfg {
    std::map<std::string, glm::dvec2> joints;
    std::vector<std::string> order;  // as listed
    int width = -1, height = -1;
};

Result<Cfg> readCfg(const std::filesystem::path& p) {
    YAML::Node root;
    try {
        root = YAML::LoadFile(p.string());
    } catch (const YAML::BadFile&) {
        return fail(Errc::NotFound, p.string() + ": cannot open");
    } catch (const YAML::Exception& e) {
        return fail(Errc::ParseError, p.string() + ": not valid YAML: " + e.what());
    }
    Cfg cfg;
    try {
        if (!root.IsMap()) {
            return fail(Errc::ParseError, p.string() + ": expected a mapping at the top");
        }
        if (root["width"] && root["width"].IsScalar()) {
            cfg.width = root["width"].as<int>();
        }
        if (root["height"] && root["height"].IsScalar()) {
            cfg.height = root["height"].as<int>();
        }
        const YAML::Node sk = root["skeleton"];
        if (!sk || !sk.IsSequence()) {
            return fail(Errc::ParseError, p.string() + ": no 'skeleton' list");
        }
        for (std::size_t i = 0; i < sk.size(); ++i) {
            const YAML::Node j = sk[i];
            const std::string where =
                p.filename().string() + ": skeleton[" + std::to_string(i) + "]";
            if (!j.IsMap() || !j["name"] || !j["name"].IsScalar()) {
                return fail(Errc::ParseError, where + ": needs a 'name'");
            }
            const auto name = j["name"].as<std::string>();
            const YAML::Node loc = j["loc"];
            if (!loc || !loc.IsSequence() || loc.size() != 2) {
                return fail(Errc::ParseError, where + " (" + name + "): 'loc' must be [x, y]");
            }
            const glm::dvec2 v{loc[0].as<double>(), loc[1].as<double>()};
            if (!std::isfinite(v.x) || !std::isfinite(v.y)) {
                return fail(Errc::ParseError, where + " (" + name + "): 'loc' is not finite");
            }
            if (!cfg.joints.emplace(name, v).second) {
                return fail(Errc::ParseError, where + ": joint '" + name + "' appears twice");
            }
            cfg.order.push_back(name);
        }
    } catch (const YAML::Exception& e) {
        return fail(Errc::ParseError, p.string() + ": " + e.what());
    }
    return cfg;
}

}  // namespace

Result<Annotation> importAnimatedDrawings(const std::filesystem::path& dir, ImportNotes* notes,
                                          const ImportOptions& options) {
    ImportNotes local;
    ImportNotes& out = notes ? *notes : local;
    auto cfg = readCfg(dir / "char_cfg.yaml");
    if (!cfg) {
        return tl::unexpected(cfg.error());
    }

    std::vector<std::string> missing, extra;
    for (int j = 0; j < kJointCount; ++j) {
        const std::string n{kJointNames[static_cast<std::size_t>(j)]};
        if (!cfg->joints.count(n)) {
            missing.push_back(n);
        }
    }
    for (const auto& n : cfg->order) {
        if (!jointFromName(n)) {
            extra.push_back(n);
        }
    }
    if (!missing.empty()) {
        std::string msg = "the skeleton of char_cfg.yaml (" + std::to_string(cfg->order.size()) +
                          " joints) is not the 16-joint biped skeleton Paper Puppet rigs: "
                          "missing " +
                          joinNames(missing);
        if (!extra.empty()) {
            msg += "; it has instead " + joinNames(extra) +
                   " (a character with more or fewer limbs, such as six arms or four legs)";
        }
        msg += ". Run `puppet annotate` on its texture.png to fit a biped skeleton instead.";
        return fail(Errc::Unsupported, msg);
    }
    if (!extra.empty()) {
        out.lines.push_back("ignored joints that are not part of the biped: " + joinNames(extra));
    }

    auto tex = readImage(dir / "texture.png", cv::IMREAD_UNCHANGED);
    if (!tex) {
        return tl::unexpected(tex.error());
    }
    auto maskImg = readImage(dir / "mask.png", cv::IMREAD_GRAYSCALE);
    if (!maskImg) {
        return tl::unexpected(maskImg.error());
    }
    if (tex->size() != maskImg->size()) {
        return fail(Errc::Corrupt, "texture.png is " + std::to_string(tex->cols) + "x" +
                                       std::to_string(tex->rows) + " but mask.png is " +
                                       std::to_string(maskImg->cols) + "x" +
                                       std::to_string(maskImg->rows));
    }
    if ((cfg->width >= 0 && cfg->width != tex->cols) ||
        (cfg->height >= 0 && cfg->height != tex->rows)) {
        return fail(Errc::Corrupt, "char_cfg.yaml says " + std::to_string(cfg->width) + "x" +
                                       std::to_string(cfg->height) + " but texture.png is " +
                                       std::to_string(tex->cols) + "x" + std::to_string(tex->rows));
    }
    if (tex->depth() != CV_8U) {
        return fail(Errc::Unsupported, "texture.png must have 8 bits per channel");
    }

    Annotation a;
    switch (tex->channels()) {
        case 4:
            a.image = *tex;
            break;
        case 3:
            cv::cvtColor(*tex, a.image, cv::COLOR_BGR2BGRA);
            break;
        case 1:
            cv::cvtColor(*tex, a.image, cv::COLOR_GRAY2BGRA);
            break;
        default:
            return fail(Errc::Unsupported, "texture.png: unsupported channel count");
    }

    const cv::Mat1b bin = image::binarize(*maskImg);
    const int total = cv::countNonZero(bin);
    if (total == 0) {
        return fail(Errc::NoFigure, "mask.png has no figure pixel");
    }
    int pieces = 0;
    cv::Mat1b mask = image::largestComponent(bin, &pieces);
    if (pieces > 1) {
        out.lines.push_back("mask.png has " + std::to_string(pieces) +
                            " pieces; kept the largest (dropped " +
                            std::to_string(total - cv::countNonZero(mask)) + " px)");
    }
    const int before = cv::countNonZero(mask);
    mask = image::fillHoles(mask, 16.0);
    if (const int filled = cv::countNonZero(mask) - before; filled > 0) {
        out.lines.push_back("filled " + std::to_string(filled) + " px of holes under 16 px");
    }
    a.mask = mask;

    // Joints: the predecessor's loc is in texture pixels, x right, y down (same as ours).
    cv::Mat1f dist;
    cv::distanceTransform(~mask, dist, cv::DIST_L2, cv::DIST_MASK_PRECISE);
    std::vector<cv::Point> figurePixels;
    const double tol = jointTolerancePx(mask);
    for (int j = 0; j < kJointCount; ++j) {
        const std::string n{kJointNames[static_cast<std::size_t>(j)]};
        glm::dvec2 p = cfg->joints.at(n);
        const int x = std::clamp(static_cast<int>(std::lround(p.x)), 0, mask.cols - 1);
        const int y = std::clamp(static_cast<int>(std::lround(p.y)), 0, mask.rows - 1);
        const bool inside = x == std::lround(p.x) && y == std::lround(p.y);
        if (!inside || dist(y, x) > tol) {
            if (figurePixels.empty()) {
                cv::findNonZero(mask, figurePixels);
            }
            const auto q = *std::min_element(
                figurePixels.begin(), figurePixels.end(), [&](cv::Point u, cv::Point v) {
                    return std::hypot(u.x - p.x, u.y - p.y) < std::hypot(v.x - p.x, v.y - p.y);
                });
            {
                out.lines.push_back("moved " + n + " from (" + std::to_string(p.x) + ", " +
                                    std::to_string(p.y) + ") onto the mask at (" +
                                    std::to_string(q.x) + ", " + std::to_string(q.y) + ")");
                p = {q.x, q.y};
            }
        }
        a.joints[static_cast<std::size_t>(j)] = p;
    }

    a.leftFoot = {true, Dir::None};
    a.rightFoot = {true, Dir::None};
    a.source.image = (dir / "texture.png").string();
    a.source.imageSize = a.image.size();
    a.source.drawingToImage = cv::Matx33d::eye();
    if (options.findCues) {
        const CueReport cues = findCues(a);
        out.lines.push_back("cues: " + cues.note + ", face " + std::string(name(cues.face)) +
                            ", feet " + std::string(name(a.leftFoot.dir)) + "/" +
                            std::string(name(a.rightFoot.dir)));
    }
    if (auto ok = validate(a); !ok) {
        return fail(ok.error().code, "imported character is not valid: " + ok.error().message);
    }
    return a;
}

}  // namespace puppet::annotation
