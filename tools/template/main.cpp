// puppet-template -o template.pdf|template.png [--paper a4|letter] [--dpi 150]
//
// The drawing template: a blank sheet with four ArUco markers (DICT_4X4_50, ids 0..3 at the
// corners) that `puppet annotate` and the kiosk register exactly (core/image/Template.hpp). The
// PDF is vector (one filled square per marker cell) and prints at the paper's size; the PNG is
// a raster at --dpi. Children draw anywhere between the markers.

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <sstream>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <opencv2/imgcodecs.hpp>

#include <puppet/base/BinaryIO.hpp>
#include <puppet/image/Template.hpp>

namespace {

using puppet::image::TemplateLayout;

// A one-page PDF with the markers as filled rectangles (PDF 1.4, no fonts, no images).
std::string templatePdf(const TemplateLayout& layout) {
    const double pt = 72.0 / 25.4;  // points per mm
    const double pageW = layout.pageWidthMm * pt, pageH = layout.pageHeightMm * pt;
    std::ostringstream content;
    content.setf(std::ios::fixed);
    content.precision(3);
    content << "0 g\n";
    for (int i = 0; i < 4; ++i) {
        const cv::Mat1b cells = puppet::image::markerCells(layout.ids[static_cast<std::size_t>(i)]);
        const auto c = layout.markerCornersMm(i);
        const double cell = layout.markerMm / cells.cols;
        for (int r = 0; r < cells.rows; ++r) {
            for (int q = 0; q < cells.cols; ++q) {
                if (!cells(r, q)) {
                    continue;
                }
                // PDF's origin is the bottom-left corner, y up.
                const double x = (c[0].x + q * cell) * pt;
                const double y = pageH - (c[0].y + (r + 1) * cell) * pt;
                content << x << ' ' << y << ' ' << cell * pt << ' ' << cell * pt << " re\n";
            }
        }
    }
    content << "f\n";
    const std::string stream = content.str();

    std::ostringstream pdf;
    pdf.setf(std::ios::fixed);
    pdf.precision(2);
    std::vector<std::size_t> offsets;
    pdf << "%PDF-1.4\n";
    const auto object = [&](const std::string& body) {
        offsets.push_back(static_cast<std::size_t>(pdf.tellp()));
        pdf << offsets.size() << " 0 obj\n" << body << "\nendobj\n";
    };
    object("<< /Type /Catalog /Pages 2 0 R >>");
    object("<< /Type /Pages /Kids [3 0 R] /Count 1 >>");
    std::ostringstream page;
    page.setf(std::ios::fixed);
    page.precision(2);
    page << "<< /Type /Page /Parent 2 0 R /MediaBox [0 0 " << pageW << ' ' << pageH
         << "] /Contents 4 0 R /Resources << >> >>";
    object(page.str());
    object("<< /Length " + std::to_string(stream.size()) + " >>\nstream\n" + stream + "endstream");
    const std::size_t xref = static_cast<std::size_t>(pdf.tellp());
    pdf << "xref\n0 " << offsets.size() + 1 << "\n0000000000 65535 f \n";
    for (const std::size_t o : offsets) {
        char line[32];
        std::snprintf(line, sizeof line, "%010zu 00000 n \n", o);
        pdf << line;
    }
    pdf << "trailer\n<< /Size " << offsets.size() + 1 << " /Root 1 0 R >>\nstartxref\n"
        << xref << "\n%%EOF\n";
    return pdf.str();
}

}  // namespace

int main(int argc, char** argv) {
    CLI::App app{"Print the Paper Puppet drawing template (ArUco corner markers) as PDF or PNG."};
    std::string out, paper = "a4";
    double dpi = 150.0;
    app.add_option("-o,--output", out, "template.pdf or template.png")->required();
    app.add_option("--paper", paper, "a4 (210 x 297 mm) or letter (216 x 279 mm)")
        ->check(CLI::IsMember({"a4", "letter"}));
    app.add_option("--dpi", dpi, "PNG resolution (dots per inch)")->check(CLI::Range(50.0, 600.0));
    CLI11_PARSE(app, argc, argv);
    if (!std::isfinite(dpi)) {  // CLI::Range lets NaN through
        std::fprintf(stderr, "puppet-template: --dpi must be a number within 50..600\n");
        return 2;
    }
    if (!puppet::image::haveTemplateSupport()) {
        std::fprintf(stderr, "puppet-template: this build has no OpenCV aruco module\n");
        return 1;
    }
    const TemplateLayout layout =
        paper == "letter" ? puppet::image::letterLayout() : puppet::image::a4Layout();
    const bool pdf = out.size() > 4 && out.compare(out.size() - 4, 4, ".pdf") == 0;
    const bool png = out.size() > 4 && out.compare(out.size() - 4, 4, ".png") == 0;
    if (!pdf && !png) {
        std::fprintf(stderr, "puppet-template: the output must end in .pdf or .png\n");
        return 2;
    }
    std::vector<std::uint8_t> bytes;
    if (pdf) {
        const std::string text = templatePdf(layout);
        bytes.assign(text.begin(), text.end());
    } else {
        try {
            if (!cv::imencode(".png", puppet::image::renderTemplate(layout, dpi), bytes)) {
                std::fprintf(stderr, "puppet-template: cannot encode the PNG\n");
                return 1;
            }
        } catch (const cv::Exception& e) {
            std::fprintf(stderr, "puppet-template: cannot make the PNG: %s\n", e.what());
            return 1;
        }
    }
    if (auto st = puppet::bin::writeFile(out, bytes); !st) {
        std::fprintf(stderr, "puppet-template: %s\n", st.error().message.c_str());
        return 1;
    }
    return 0;
}
