// `puppet rig-show FILE.rig -o DIR`: writes PNGs of every view's masks, textures, mesh
// wireframes and part layers, so that a person can look at a rig.

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <puppet/rig/RigFile.hpp>

#include "Command.hpp"

namespace {

using namespace puppet;

// The front texture with the mesh drawn over it at `scale`, handles as red dots.
cv::Mat wireframe(const rig::View& view, const rig::Variant& var, const rig::Texture& tex,
                  int scale) {
    cv::Mat4b base = tex.rgba;
    cv::Mat3b img(base.rows * scale, base.cols * scale, cv::Vec3b(255, 255, 255));
    cv::Mat4b big;
    cv::resize(base, big, img.size(), 0, 0, cv::INTER_NEAREST);
    for (int y = 0; y < img.rows; ++y) {
        for (int x = 0; x < img.cols; ++x) {
            const cv::Vec4b c = big(y, x);
            const double a = c[3] / 255.0 * 0.6;
            for (int k = 0; k < 3; ++k) {
                img(y, x)[k] = static_cast<std::uint8_t>(c[k] * a + 255 * (1 - a));
            }
        }
    }
    auto toImg = [&](glm::dvec2 c) {
        const double x = c.x + view.rootPx.x - tex.origin.x, y = view.rootPx.y - c.y - tex.origin.y;
        return cv::Point2d((x + 0.5) * scale, (y + 0.5) * scale);
    };
    const int shift = 4;
    auto fixed = [&](cv::Point2d p) {
        return cv::Point(static_cast<int>(p.x * (1 << shift)),
                         static_cast<int>(p.y * (1 << shift)));
    };
    for (const auto& t : var.mesh.triangles) {
        std::vector<cv::Point> pts;
        for (auto v : t) {
            pts.push_back(fixed(toImg(var.mesh.rest[v])));
        }
        cv::polylines(img, pts, true, cv::Scalar(120, 60, 0), 1, cv::LINE_AA, shift);
    }
    for (auto h : var.handleVertices) {
        cv::circle(img, fixed(toImg(var.mesh.rest[h])), 3 * (1 << shift), cv::Scalar(0, 0, 230),
                   cv::FILLED, cv::LINE_AA, shift);
    }
    return img;
}

int runRigShow(int argc, char** argv) {
    CLI::App app{"Write PNGs of a rig's views: masks, textures, mesh wireframes, part layers."};
    std::string in, outDir;
    app.add_option("FILE", in, "rig file")->required();
    app.add_option("-o,--output", outDir, "output folder (created if missing)")->required();
    try {
        app.parse(argc, argv);
    } catch (const CLI::ParseError& e) {
        return app.exit(e) == 0 ? cli::kExitOk : cli::kExitUsage;
    }
    rig::LoadOptions lo;
    lo.factorize = false;
    auto r = rig::load(in, lo);
    if (!r) {
        std::fprintf(stderr, "puppet rig-show: %s\n", r.error().message.c_str());
        return cli::kExitBadInput;
    }
    std::error_code ec;
    std::filesystem::create_directories(outDir, ec);
    if (ec) {
        std::fprintf(stderr, "puppet rig-show: %s: %s\n", outDir.c_str(), ec.message().c_str());
        return cli::kExitBadInput;
    }
    const std::filesystem::path dir(outDir);
    bool ok = true;
    auto write = [&](const std::string& file, const cv::Mat& img) {
        if (!cv::imwrite((dir / file).string(), img)) {
            std::fprintf(stderr, "puppet rig-show: cannot write %s\n", (dir / file).c_str());
            ok = false;
        }
    };
    for (const auto& view : r->views) {
        const std::string side(name(view.side));
        for (std::size_t k = 0; k < view.variants.size(); ++k) {
            const auto& var = view.variants[k];
            const std::string stem = side + "_variant" + std::to_string(k) + "_" +
                                     std::string(name(var.feet.dl)) + "-" +
                                     std::string(name(var.feet.dr));
            const auto& front = r->textures[static_cast<std::size_t>(var.textureFront)];
            const auto& back = r->textures[static_cast<std::size_t>(var.textureBack)];
            cv::Mat1b mask;
            cv::extractChannel(front.rgba, mask, 3);
            write(stem + "_mask.png", mask);
            write(stem + "_front.png", front.rgba);
            write(stem + "_back.png", back.rgba);
            // Twice the size to see the edges, up to 2048 px textures (a 16384 px one would need
            // about 2 GB at twice its size; at its own size about 1 GB still).
            const int scale = std::max(front.rgba.cols, front.rgba.rows) <= 2048 ? 2 : 1;
            write(stem + "_mesh.png", wireframe(view, var, front, scale));
        }
        for (const auto& p : view.parts) {
            if (p.texture >= 0) {
                write(side + "_part" + std::to_string(p.partId) + ".png",
                      r->textures[static_cast<std::size_t>(p.texture)].rgba);
            }
        }
    }
    if (r->background >= 0) {
        write("background.png", r->textures[static_cast<std::size_t>(r->background)].rgba);
    }
    return ok ? cli::kExitOk : cli::kExitBadInput;
}

const puppet::cli::Register reg{
    {"rig-show", "write PNGs of a rig's views, masks, textures and meshes", &runRigShow}};

}  // namespace
