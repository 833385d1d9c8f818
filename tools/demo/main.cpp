// puppet-demo-drawing: writes the project's own demo drawing, a childlike figure drawn
// procedurally with marker and crayon, as a photo of the page (for the whole pipeline) and,
// optionally, as a flat page.

#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <opencv2/imgcodecs.hpp>

#include "Drawing.hpp"

int main(int argc, char** argv) {
    CLI::App app{"puppet-demo-drawing: the demo drawing, drawn procedurally"};
    std::string photo, page;
    int width = 1131;
    std::uint32_t seed = 7;
    std::string size = "1600x1200";
    app.add_option("-o,--output", photo, "the photo of the page (PNG)")->required();
    app.add_option("--page", page, "also write the flat page (PNG)");
    app.add_option("--page-width", width, "page width in px (A4 proportions)")
        ->check(CLI::Range(200, 4000));
    app.add_option("--photo-size", size, "photo size WxH");
    app.add_option("--seed", seed, "another seed draws another, similar figure");
    CLI11_PARSE(app, argc, argv);
    int pw = 0, ph = 0;
    if (std::sscanf(size.c_str(), "%dx%d", &pw, &ph) != 2 || pw < 200 || ph < 200 || pw > 8000 ||
        ph > 8000) {
        std::fprintf(stderr, "puppet-demo-drawing: --photo-size '%s' is not WxH within 200..8000\n",
                     size.c_str());
        return 2;
    }
    for (const std::string* f : {&photo, &page}) {
        if (!f->empty() && std::filesystem::path(*f).extension() != ".png") {
            std::fprintf(stderr, "puppet-demo-drawing: %s: the output must end in .png\n",
                         f->c_str());
            return 2;
        }
    }
    const cv::Mat3b flat = puppet::demo::drawPage(width, seed);
    const cv::Mat3b shot = puppet::demo::photograph(flat, {pw, ph}, seed);
    const std::vector<int> png = {cv::IMWRITE_PNG_COMPRESSION, 6};
    if (!cv::imwrite(photo, shot, png)) {
        std::fprintf(stderr, "puppet-demo-drawing: cannot write %s\n", photo.c_str());
        return 1;
    }
    if (!page.empty() && !cv::imwrite(page, flat, png)) {
        std::fprintf(stderr, "puppet-demo-drawing: cannot write %s\n", page.c_str());
        return 1;
    }
    return 0;
}
