#include <algorithm>
#include <chrono>
#include <cmath>

#include <opencv2/imgproc.hpp>

#include <puppet/annotation/Cues.hpp>
#include <puppet/annotation/Document.hpp>
#include <puppet/annotation/Understand.hpp>
#include <puppet/image/Lighting.hpp>
#include <puppet/image/MaskOps.hpp>
#include <puppet/image/Quality.hpp>

namespace puppet::annotation {
namespace {

using Clock = std::chrono::steady_clock;

double msSince(Clock::time_point& t) {
    const auto now = Clock::now();
    const double ms = std::chrono::duration<double, std::milli>(now - t).count();
    t = now;
    return ms;
}

cv::Point2d apply(const cv::Matx33d& h, cv::Point2d p) {
    const cv::Vec3d v = h * cv::Vec3d(p.x, p.y, 1.0);
    return {v[0] / v[2], v[1] / v[2]};
}

}  // namespace

cv::Point2d toImage(const Annotation& a, glm::dvec2 p) {
    return apply(a.source.drawingToImage, {p.x, p.y});
}

namespace {

Result<Understanding> understandImage(const cv::Mat3b& image, const UnderstandOptions& o) {
    Understanding u;
    const auto start = Clock::now();
    auto t = start;

    // --- the page --------------------------------------------------------------------------
    // One area-averaged copy of at most 1280 px serves the page search and the working page;
    // only the drawing is cut from the full frame.
    const image::Preview preview = image::makePreview(image, 1280);
    auto page = image::findPage(image, preview, o.page);
    if (!page) {
        return tl::unexpected(page.error());
    }
    u.pageKind = page->kind;
    if (page->cutOff && page->kind != image::PageKind::Template) {
        u.warnings.push_back("page cut off: the sheet runs out of the photo");
    }
    u.ms.page = msSince(t);

    const double workScale = std::min(
        1.0, o.workSide / static_cast<double>(std::max(page->size.width, page->size.height)));
    const cv::Mat3b work =
        image::rectify(preview.image, image::inPreview(*page, preview), workScale);
    cv::Mat1b paper;
    cv::resize(page->paper, paper, work.size(), 0, 0, cv::INTER_NEAREST);
    u.ms.rectify = msSince(t);

    image::PaperLight light;
    const cv::Mat3b norm = image::normalizeLighting(work, paper, &light);
    if (light.paperLuma < 45.0) {
        return refuse(Refusal::TooDark,
                      "the photo is too dark: the paper can hardly be seen (more light)");
    }
    if (light.paperLuma < 90.0) {
        u.warnings.push_back("dark photo: the paper is dim");
    }
    u.ms.lighting = msSince(t);

    // --- the figure ------------------------------------------------------------------------
    // The threshold is local (illumination-invariant by itself) and runs on the photo as it is,
    // like the predecessor; normalization is for the drawing people see.
    auto fig = image::segmentFigure(work, paper, o.figure);
    if (!fig) {
        return tl::unexpected(fig.error());
    }
    const image::Sharpness sharp = image::measureSharpness(norm, fig->ink);
    if (sharp.edgeWidthPx > image::kBlurredEdgeWidth) {
        return refuse(Refusal::Blurred,
                      "the photo is blurred: hold the camera still and let it focus");
    }
    if (sharp.edgeWidthPx > image::kSoftEdgeWidth) {
        u.warnings.push_back("soft photo: the lines are slightly blurred");
    }
    const cv::Rect box = fig->box;
    const cv::Rect workRect({0, 0}, work.size());
    // The paper's rim is left out of the paper mask, so a figure running off a sheet seen whole
    // ends short of the photo's edge: segmentFigure tells (it leaves the paper), and a person
    // should look.
    if (fig->leavesPaper) {
        u.warnings.push_back("figure cut off: it runs off the edge of the page");
        u.doubtful = true;
    } else if ((page->kind != image::PageKind::Cropped || page->cutOff) &&
               (box & cv::Rect(1, 1, work.cols - 2, work.rows - 2)) != box) {
        // Said, not asked about: the kiosk photographs by itself only a drawing wholly in view,
        // and a sheet that fills the photo (a document camera close to it) with a figure drawn
        // to its edge would send every child to the check screen.
        u.warnings.push_back("figure cut off: it touches the edge of the page or photo");
    }
    // Said, not asked about: a figure's balloon or a framed picture beside it scores as high
    // (the fair-kids photo char4), and the child should not wait on a check for it.
    if (fig->secondFigure) {
        u.warnings.push_back(
            "two figures? another drawing on the page is nearly as big; the larger is used");
    }
    u.ms.figure = msSince(t);

    // --- the drawing: the figure's region of the page, margin included ----------------------
    const int m =
        std::max(4, static_cast<int>(std::lround(o.margin * std::max(box.width, box.height))));
    const cv::Rect dWork =
        cv::Rect(box.x - m, box.y - m, box.width + 2 * m, box.height + 2 * m) & workRect;
    // Drawing px per page px: the page's own resolution, at most drawingSide on the long side.
    const double dWorkLong = std::max(dWork.width, dWork.height);
    const double drawScale = std::min(1.0, o.drawingSide * workScale / dWorkLong);
    const double k = drawScale / workScale;  // drawing px per work px
    const cv::Rect roi(static_cast<int>(std::lround(dWork.x * k)),
                       static_cast<int>(std::lround(dWork.y * k)),
                       std::max(1, static_cast<int>(std::lround(dWork.width * k))),
                       std::max(1, static_cast<int>(std::lround(dWork.height * k))));
    cv::Mat3b drawing;
    cv::Mat1b mask;
    if (std::abs(k - 1.0) < 1e-9) {
        drawing = norm(dWork).clone();
        mask = fig->mask(dWork).clone();
    } else {
        const cv::Mat3b raw = image::rectify(image, *page, drawScale, roi);
        cv::Mat3f field;
        cv::resize(light.field(dWork), field, raw.size(), 0, 0, cv::INTER_LINEAR);
        drawing.create(raw.size());
        for (int y = 0; y < raw.rows; ++y) {
            for (int x = 0; x < raw.cols; ++x) {
                for (int c = 0; c < 3; ++c) {
                    drawing(y, x)[c] =
                        cv::saturate_cast<std::uint8_t>(255.f * raw(y, x)[c] / field(y, x)[c]);
                }
            }
        }
        cv::Mat1b up;
        cv::resize(fig->mask(dWork), up, raw.size(), 0, 0, cv::INTER_LINEAR);
        cv::threshold(up, up, 127, 255, cv::THRESH_BINARY);
        mask = image::fillHoles(image::largestComponent(up));
    }
    Annotation& a = u.annotation;
    cv::cvtColor(drawing, a.image, cv::COLOR_BGR2BGRA);
    a.mask = mask;
    a.source.imageSize = image.size();
    a.source.drawingToImage = image::rectifiedToImage(*page, drawScale, roi);
    u.ms.drawing = msSince(t);

    // --- joints ----------------------------------------------------------------------------
    auto fit = fitSkeleton(a.mask, o.skeleton);
    if (!fit) {
        return tl::unexpected(fit.error());
    }
    a.joints = fit->joints;
    u.confidence = fit->confidence;
    u.skeletonNote = fit->note;
    u.axis = fit->axis;
    if (fit->fallback || fit->confidence < 0.2) {
        u.warnings.push_back(
            "this may not be a figure standing on two legs with two arms: the "
            "skeleton is a best guess, please check the joints");
    }
    a.leftFoot = {true, Dir::None};
    a.rightFoot = {true, Dir::None};
    u.ms.skeleton = msSince(t);

    // --- orientation cues ------------------------------------------------------------------
    if (o.findCues) {
        findCues(a);
    }
    u.ms.cues = msSince(t);

    // Joints that came out on top of each other: a mark too thin or too small to be a figure.
    if (shortBone(a)) {
        return fail(Errc::NoFigure,
                    "no arms and legs could be found: the drawing is too thin or too small "
                    "(draw a bigger figure with a body)");
    }
    if (auto ok = validate(a); !ok) {
        return fail(Errc::Internal,
                    "the understood drawing does not validate: " + ok.error().message);
    }
    u.ms.total = std::chrono::duration<double, std::milli>(Clock::now() - start).count();
    return u;
}

}  // namespace

Result<Understanding> understand(const cv::Mat3b& image, const UnderstandOptions& o) {
    if (image.empty()) {
        return fail(Errc::InvalidArgument, "the image is empty");
    }
    // A photo of a page is never this small or this narrow (and the page search's preview would
    // lose its proportions).
    constexpr int kMinSide = 64;
    constexpr int kMaxAspect = 10;
    const int shortSide = std::min(image.cols, image.rows);
    const int longSide = std::max(image.cols, image.rows);
    if (shortSide < kMinSide || longSide > kMaxAspect * shortSide) {
        return refuse(Refusal::NoPage, "the photo is " + std::to_string(image.cols) + "x" +
                                           std::to_string(image.rows) +
                                           " px: too small or too narrow to show a page");
    }
    // What a library can still throw (OpenCV on an image it cannot take, memory) is an answer
    // too: the kiosk shows a picture, the command line a message.
    try {
        return understandImage(image, o);
    } catch (const cv::Exception& e) {
        return fail(Errc::Internal, std::string("understanding failed in OpenCV: ") + e.what());
    } catch (const std::bad_alloc&) {
        return fail(Errc::Internal, "understanding ran out of memory");
    }
}

cv::Mat1b maskInImage(const Annotation& a, cv::Size imageSize) {
    cv::Mat1b out(imageSize, std::uint8_t{0});
    if (a.mask.empty() || imageSize.area() == 0) {
        return out;
    }
    // Only the drawing's footprint in the image is warped.
    const cv::Matx33d& h = a.source.drawingToImage;
    std::vector<cv::Point2f> corners;
    for (cv::Point2d p : {cv::Point2d(0, 0), cv::Point2d(a.mask.cols, 0),
                          cv::Point2d(a.mask.cols, a.mask.rows), cv::Point2d(0, a.mask.rows)}) {
        const cv::Point2d q = apply(h, p);
        corners.emplace_back(static_cast<float>(q.x), static_cast<float>(q.y));
    }
    cv::Rect r = cv::boundingRect(corners);
    r.x -= 2;
    r.y -= 2;
    r.width += 4;
    r.height += 4;
    r &= cv::Rect({0, 0}, imageSize);
    if (r.area() == 0) {
        return out;
    }
    const cv::Matx33d shift(1, 0, -r.x, 0, 1, -r.y, 0, 0, 1);
    cv::Mat1b part;
    cv::warpPerspective(a.mask, part, cv::Mat(shift * h), r.size(), cv::INTER_LINEAR,
                        cv::BORDER_CONSTANT, 0);
    cv::threshold(part, out(r), 127, 255, cv::THRESH_BINARY);
    return out;
}

cv::Mat3b drawOverlay(const Annotation& a, const std::vector<std::vector<cv::Point2d>>& axis) {
    cv::Mat3b out;
    cv::cvtColor(a.image, out, cv::COLOR_BGRA2BGR);
    const double scale = std::max(a.image.cols, a.image.rows) / 512.0;
    const int thick = std::max(1, static_cast<int>(std::lround(2 * scale)));
    const auto pt = [](glm::dvec2 p) {
        return cv::Point(static_cast<int>(std::lround(p.x)), static_cast<int>(std::lround(p.y)));
    };
    // The figure's outline in green, the medial axis in thin grey.
    std::vector<std::vector<cv::Point>> contours;
    cv::findContours(a.mask.clone(), contours, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_SIMPLE);
    cv::drawContours(out, contours, -1, {60, 180, 60}, thick);
    for (const auto& poly : axis) {
        for (std::size_t i = 1; i < poly.size(); ++i) {
            cv::line(out, poly[i - 1], poly[i], {160, 160, 160}, 1, cv::LINE_AA);
        }
    }
    // Parts: outlines in magenta (oriented ones with an arrow).
    for (const auto& p : a.parts) {
        if (p.mask.empty()) {
            continue;
        }
        std::vector<std::vector<cv::Point>> pc;
        cv::findContours(p.mask.clone(), pc, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_SIMPLE);
        cv::drawContours(out, pc, -1, {200, 0, 200}, thick);
        if (p.dir != Dir::None && !pc.empty()) {
            const cv::Rect b = cv::boundingRect(pc[0]);
            const cv::Point c(b.x + b.width / 2, b.y + b.height / 2);
            const int len = std::max(6, b.width);
            cv::arrowedLine(out, c, c + cv::Point(p.dir == Dir::Left ? -len : len, 0),
                            {200, 0, 200}, thick);
        }
    }
    // Bones: the figure's left in blue, right in red, the spine in yellow (BGR).
    for (int j = 1; j < kJointCount; ++j) {
        const int p = kJointParent[static_cast<std::size_t>(j)];
        const std::string_view n = kJointNames[static_cast<std::size_t>(j)];
        const cv::Scalar colour = n.rfind("left_", 0) == 0    ? cv::Scalar(255, 80, 0)
                                  : n.rfind("right_", 0) == 0 ? cv::Scalar(0, 0, 255)
                                                              : cv::Scalar(0, 200, 255);
        cv::line(out, pt(a.joints[static_cast<std::size_t>(p)]),
                 pt(a.joints[static_cast<std::size_t>(j)]), colour, thick, cv::LINE_AA);
    }
    for (int j = 0; j < kJointCount; ++j) {
        cv::circle(out, pt(a.joints[static_cast<std::size_t>(j)]), thick + 2, {0, 0, 0}, cv::FILLED,
                   cv::LINE_AA);
        cv::circle(out, pt(a.joints[static_cast<std::size_t>(j)]), thick + 1, {255, 255, 255},
                   cv::FILLED, cv::LINE_AA);
    }
    // Feet directions: an arrow at each ankle that faces a side.
    const std::pair<const Foot*, Joint> feet[2] = {{&a.leftFoot, Joint::LeftFoot},
                                                   {&a.rightFoot, Joint::RightFoot}};
    for (const auto& [f, j] : feet) {
        if (f->present && f->dir != Dir::None) {
            const cv::Point c = pt(a.joints[static_cast<std::size_t>(index(j))]);
            const int len = static_cast<int>(20 * scale);
            cv::arrowedLine(out, c, c + cv::Point(f->dir == Dir::Left ? -len : len, 0),
                            {0, 140, 255}, thick);
        }
    }
    return out;
}

}  // namespace puppet::annotation
