// `puppet annotate IMAGE -o DIR [--json]`: automatic drawing understanding of one photo or scan.
//
// Writes DIR/annotations.json (the document; its drawing is DIR/texture.png, its figure mask
// DIR/drawing_mask.png, both in drawing px), DIR/mask.png (the figure in input-image px, same
// size as the input after EXIF orientation, figure = 255) and DIR/overlay.png (joints, skeleton
// and parts drawn on the drawing). With --json, prints one object; coordinates are input-image px:
//   {"figure": true, "bbox": [x, y, w, h], "joints": {"root": [x, y], ...}, "parts": [{id, label,
//    parent, parent_kind, translate, dir, enclosed, hide_on_back, bbox}], "segments": [...],
//    "feet": {"left": {present, dir}, "right": {...}}, "page": "outline|template|cropped",
//    "confidence": 0..1, "warnings": [...], "image_size", "drawing_size", "ms": total,
//    "stage_ms": {read, page, rectify, lighting, figure, drawing, skeleton, cues, understand,
//    write}}
//   {"figure": false, "reason": "...", "ms": total} when there is no figure (exit 3) or the
//   image cannot be read (exit 1).
// Exit 0 figure found, 3 no figure (with the reason), 2 usage, 1 unreadable input (or a failure
// to write, or an internal error: the message says which).

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <puppet/annotation/Document.hpp>
#include <puppet/annotation/Understand.hpp>
#include <puppet/base/BinaryIO.hpp>
#include <puppet/image/Read.hpp>

#include "Command.hpp"

namespace {

using ojson = nlohmann::ordered_json;
using namespace puppet;

const char* pageName(image::PageKind k) {
    switch (k) {
        case image::PageKind::Outline:
            return "outline";
        case image::PageKind::Template:
            return "template";
        case image::PageKind::Cropped:
            return "cropped";
    }
    return "cropped";
}

ojson point(cv::Point2d p) {
    return ojson::array({std::round(p.x * 10.0) / 10.0, std::round(p.y * 10.0) / 10.0});
}

// The bounding box in input px of a drawing-px mask.
cv::Rect boxInImage(const annotation::Annotation& a, const cv::Mat1b& m) {
    const cv::Rect b = cv::boundingRect(m);
    std::vector<cv::Point2f> pts;
    for (cv::Point2d p :
         {cv::Point2d(b.x, b.y), cv::Point2d(b.x + b.width, b.y),
          cv::Point2d(b.x + b.width, b.y + b.height), cv::Point2d(b.x, b.y + b.height)}) {
        const cv::Point2d q = annotation::toImage(a, {p.x, p.y});
        pts.emplace_back(static_cast<float>(q.x), static_cast<float>(q.y));
    }
    return cv::boundingRect(pts);
}

int runAnnotate(int argc, char** argv) {
    CLI::App app{
        "Understand a drawing automatically: page, figure mask, 16 joints and "
        "orientation cues, written as an annotation document."};
    std::string input, outDir;
    bool json = false, noCues = false;
    app.add_option("IMAGE", input, "photo or scan of the drawing (JPEG or PNG)")->required();
    app.add_option("-o,--output", outDir, "output folder (created if missing)")->required();
    app.add_flag("--json", json, "print the result as one JSON object");
    app.add_flag("--no-cues", noCues, "skip the orientation cues (parts, faces, feet)");
    try {
        app.parse(argc, argv);
    } catch (const CLI::ParseError& e) {
        return app.exit(e) == 0 ? cli::kExitOk : cli::kExitUsage;
    }

    const auto t0 = std::chrono::steady_clock::now();
    auto img = image::readImage(input);
    const double readMs =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    if (!img) {
        std::fprintf(stderr, "puppet annotate: %s\n", img.error().message.c_str());
        if (json) {
            std::printf("%s\n", ojson{{"figure", false},
                                      {"reason", img.error().message},
                                      {"ms", std::round(readMs * 10.0) / 10.0}}
                                    .dump()
                                    .c_str());
        }
        return cli::kExitBadInput;
    }
    annotation::UnderstandOptions options;
    options.findCues = !noCues;
    auto u = annotation::understand(*img, options);
    if (!u) {
        const bool noFigure = u.error().code == Errc::NoFigure || u.error().code == Errc::BadImage;
        std::fprintf(stderr, "puppet annotate: %s: %s\n", noFigure ? "no figure" : "error",
                     u.error().message.c_str());
        // Nothing is written; an earlier result there is left alone, but must not pass for
        // this photo's (a `puppet rig` of the folder would rig the earlier drawing).
        std::error_code ec;
        if (std::filesystem::exists(std::filesystem::path(outDir) / annotation::kDocumentFile,
                                    ec)) {
            std::fprintf(stderr,
                         "puppet annotate: nothing was written: %s still holds an earlier "
                         "annotation, not this photo's\n",
                         outDir.c_str());
        }
        if (json) {
            const double total =
                std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0)
                    .count();
            std::printf("%s\n", ojson{{"figure", false},
                                      {"reason", u.error().message},
                                      {"ms", std::round(total * 10.0) / 10.0}}
                                    .dump()
                                    .c_str());
        }
        return noFigure ? cli::kExitNoFigure : cli::kExitBadInput;
    }
    annotation::Annotation& a = u->annotation;
    a.source.image = input;

    const auto w0 = std::chrono::steady_clock::now();
    // The two pictures beside the document are written first (under temporary names) and
    // committed after it: a failure to write anything leaves the folder's files as they were
    // (only the folder itself may be new); a rename failing after the document's would be
    // said, and the pictures would be the earlier ones.
    const std::filesystem::path dir(outDir);
    const cv::Mat1b imageMask = annotation::maskInImage(a, img->size());
    std::vector<bin::PendingFile> pictures;
    {
        std::error_code ec;
        std::filesystem::create_directories(dir, ec);
        std::vector<std::uint8_t> png;
        for (const auto& [name, picture] :
             {std::pair<const char*, cv::Mat>{"mask.png", imageMask},
              std::pair<const char*, cv::Mat>{"overlay.png",
                                              annotation::drawOverlay(a, u->axis)}}) {
            if (!cv::imencode(".png", picture, png)) {
                std::fprintf(stderr, "puppet annotate: cannot encode %s\n", name);
                return cli::kExitBadInput;
            }
            auto pending = bin::PendingFile::write(dir / name, png);
            if (!pending) {
                std::fprintf(stderr, "puppet annotate: %s\n", pending.error().message.c_str());
                return cli::kExitBadInput;
            }
            pictures.push_back(std::move(*pending));
        }
    }
    annotation::SaveOptions save;
    save.textureFile = "texture.png";
    save.maskFile = "drawing_mask.png";
    if (auto ok = annotation::save(a, outDir, save); !ok) {
        std::fprintf(stderr, "puppet annotate: %s\n", ok.error().message.c_str());
        return cli::kExitBadInput;
    }
    for (auto& p : pictures) {
        if (auto ok = p.commit(); !ok) {
            std::fprintf(stderr, "puppet annotate: %s\n", ok.error().message.c_str());
            return cli::kExitBadInput;
        }
    }
    const double writeMs =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - w0).count();
    const double totalMs =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();

    const cv::Rect box = cv::boundingRect(imageMask);
    if (json) {
        ojson joints = ojson::object();
        for (int j = 0; j < kJointCount; ++j) {
            joints[std::string(kJointNames[static_cast<std::size_t>(j)])] =
                point(annotation::toImage(a, a.joints[static_cast<std::size_t>(j)]));
        }
        ojson parts = ojson::array();
        for (const auto& p : a.parts) {
            ojson pj = {{"id", p.id},
                        {"label", p.label},
                        {"parent", p.parent},
                        {"parent_kind", annotation::name(p.parentKind)},
                        {"translate", annotation::name(p.translate)},
                        {"dir", name(p.dir)},
                        {"enclosed", p.enclosed},
                        {"hide_on_back", p.hideOnBack}};
            if (!p.mask.empty()) {
                const cv::Rect b = boxInImage(a, p.mask);
                pj["bbox"] = {b.x, b.y, b.width, b.height};
            }
            parts.push_back(pj);
        }
        ojson segments = ojson::array();
        for (const auto& s : a.segments) {
            segments.push_back(
                {{"id", s.id}, {"label", s.label}, {"parent", s.parent}, {"dir", name(s.dir)}});
        }
        const auto r1 = [](double v) {
            return std::round(v * 10.0) / 10.0;
        };
        ojson out = {
            {"figure", true},
            {"bbox", {box.x, box.y, box.width, box.height}},
            {"joints", joints},
            {"parts", parts},
            {"segments", segments},
            {"feet",
             {{"left", {{"present", a.leftFoot.present}, {"dir", name(a.leftFoot.dir)}}},
              {"right", {{"present", a.rightFoot.present}, {"dir", name(a.rightFoot.dir)}}}}},
            {"page", pageName(u->pageKind)},
            {"confidence", std::round(u->confidence * 100.0) / 100.0},
            {"warnings", u->warnings},
            {"image_size", {img->cols, img->rows}},
            {"drawing_size", {a.image.cols, a.image.rows}},
            {"ms", r1(totalMs)},
            {"stage_ms",
             {{"read", r1(readMs)},
              {"page", r1(u->ms.page)},
              {"rectify", r1(u->ms.rectify)},
              {"lighting", r1(u->ms.lighting)},
              {"figure", r1(u->ms.figure)},
              {"drawing", r1(u->ms.drawing)},
              {"skeleton", r1(u->ms.skeleton)},
              {"cues", r1(u->ms.cues)},
              {"understand", r1(u->ms.total)},
              {"write", r1(writeMs)}}},
        };
        std::printf("%s\n", out.dump().c_str());
    } else {
        std::printf(
            "figure found: box %dx%d at (%d, %d), %zu parts, feet %s/%s, page %s, %.0f ms\n",
            box.width, box.height, box.x, box.y, a.parts.size(),
            std::string(name(a.leftFoot.dir)).c_str(), std::string(name(a.rightFoot.dir)).c_str(),
            pageName(u->pageKind), totalMs);
        for (const auto& w : u->warnings) {
            std::printf("warning: %s\n", w.c_str());
        }
    }
    return cli::kExitOk;
}

const puppet::cli::Register reg{
    {"annotate", "understand a drawing photo automatically (mask, joints, cues)", &runAnnotate}};

}  // namespace
