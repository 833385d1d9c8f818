#pragma once

// Synthetic drawings and photos for the understanding tests and benchmarks, drawn with OpenCV:
// a child-like figure with known joints and face parts, a page photographed on a textured table
// with perspective, uneven light, a shadow and a hand over its edge, scribbles and noise.

#include <array>
#include <cmath>
#include <random>

#include <opencv2/imgproc.hpp>

#include <puppet/base/Joints.hpp>

namespace puppet::testing {

struct FigureSpec {
    cv::Point2d top{600, 200};   // top of the head (page px)
    double height = 900;         // head top to soles (page px)
    int stroke = 5;              // outline width (page px)
    cv::Scalar ink{60, 40, 30};  // BGR
    bool filled = false;         // coloured-in body
    cv::Scalar fill{40, 160, 230};
    bool face = true;
    int faceDir = 0;      // -1: looks to the drawing's left (features shifted, nose out), 1: right
    bool pupils = false;  // ringed eyes with pupils instead of dot eyes
    int leftFootDir = 0, rightFootDir = 0;  // pointed feet: -1 left, 1 right (figure's own feet)
    bool armsUp = false;
};

struct FigureTruth {
    std::array<cv::Point2d, kJointCount> joints{};  // page px
    cv::Mat1b mask;                                 // page size, the filled silhouette
    cv::Rect leftEye, rightEye, mouth, nose;        // on the page (drawing's left/right eye)
};

inline cv::Point ip(cv::Point2d p) {
    return {static_cast<int>(std::lround(p.x)), static_cast<int>(std::lround(p.y))};
}

inline cv::Mat3b blankPage(cv::Size size, cv::Scalar paper = {236, 240, 242}) {
    return cv::Mat3b(
        size, cv::Vec3b(static_cast<std::uint8_t>(paper[0]), static_cast<std::uint8_t>(paper[1]),
                        static_cast<std::uint8_t>(paper[2])));
}

// Draws the figure on `page` and returns where everything is.
inline FigureTruth drawFigure(cv::Mat3b& page, const FigureSpec& s) {
    FigureTruth t;
    const double u = s.height / 10.0;
    const double cx = s.top.x, y0 = s.top.y;
    const auto P = [&](double dx, double dy) {
        return cv::Point2d(cx + dx * u, y0 + dy * u);
    };
    auto& J = t.joints;
    const auto set = [&](Joint j, cv::Point2d p) {
        J[static_cast<std::size_t>(index(j))] = p;
    };
    // Figure's right = drawing's left (negative dx).
    set(Joint::Neck, P(0, 1.0));
    set(Joint::Torso, P(0, 3.0));
    set(Joint::RightShoulder, P(-0.9, 3.0));
    set(Joint::LeftShoulder, P(0.9, 3.0));
    if (s.armsUp) {
        set(Joint::RightElbow, P(-2.2, 2.2));
        set(Joint::RightHand, P(-2.8, 0.9));
        set(Joint::LeftElbow, P(2.2, 2.2));
        set(Joint::LeftHand, P(2.8, 0.9));
    } else {
        set(Joint::RightElbow, P(-2.2, 4.1));
        set(Joint::RightHand, P(-3.2, 5.1));
        set(Joint::LeftElbow, P(2.2, 4.1));
        set(Joint::LeftHand, P(3.2, 5.1));
    }
    set(Joint::Root, P(0, 6.0));
    set(Joint::Hip, P(0, 6.0));
    set(Joint::RightHip, P(-0.55, 6.0));
    set(Joint::LeftHip, P(0.55, 6.0));
    set(Joint::RightKnee, P(-0.75, 7.7));
    set(Joint::LeftKnee, P(0.75, 7.7));
    set(Joint::RightFoot, P(-0.85, 9.3));
    set(Joint::LeftFoot, P(0.85, 9.3));

    cv::Mat1b sil(page.size(), std::uint8_t{0});
    const cv::Scalar ink = s.ink;
    const int limb = std::max(3, static_cast<int>(std::lround(0.4 * u)));
    const auto jp = [&](Joint j) {
        return J[static_cast<std::size_t>(index(j))];
    };
    // Limbs: thick strokes of the ink colour.
    const auto stroke = [&](cv::Point2d a, cv::Point2d b) {
        cv::line(page, ip(a), ip(b), ink, limb, cv::LINE_AA);
        cv::line(sil, ip(a), ip(b), 255, limb);
    };
    stroke(jp(Joint::RightShoulder), jp(Joint::RightElbow));
    stroke(jp(Joint::RightElbow), jp(Joint::RightHand));
    stroke(jp(Joint::LeftShoulder), jp(Joint::LeftElbow));
    stroke(jp(Joint::LeftElbow), jp(Joint::LeftHand));
    stroke(jp(Joint::RightHip), jp(Joint::RightKnee));
    stroke(jp(Joint::RightKnee), jp(Joint::RightFoot));
    stroke(jp(Joint::LeftHip), jp(Joint::LeftKnee));
    stroke(jp(Joint::LeftKnee), jp(Joint::LeftFoot));
    for (Joint h : {Joint::RightHand, Joint::LeftHand}) {
        cv::circle(page, ip(jp(h)), static_cast<int>(0.3 * u), ink, cv::FILLED, cv::LINE_AA);
        cv::circle(sil, ip(jp(h)), static_cast<int>(0.3 * u), 255, cv::FILLED);
    }
    // Feet: a round foot under the ankle, or a pointed one reaching to one side.
    const std::pair<Joint, int> feet[2] = {{Joint::RightFoot, s.rightFootDir},
                                           {Joint::LeftFoot, s.leftFootDir}};
    for (const auto& [j, d] : feet) {
        const cv::Point2d a = jp(j);
        if (d == 0) {
            const cv::Size ax(static_cast<int>(0.45 * u), static_cast<int>(0.3 * u));
            cv::ellipse(page, ip(a + cv::Point2d(0, 0.3 * u)), ax, 0, 0, 360, ink, cv::FILLED,
                        cv::LINE_AA);
            cv::ellipse(sil, ip(a + cv::Point2d(0, 0.3 * u)), ax, 0, 0, 360, 255, cv::FILLED);
        } else {
            const std::vector<cv::Point> tri = {ip(a + cv::Point2d(-d * 0.3 * u, -0.1 * u)),
                                                ip(a + cv::Point2d(d * 1.1 * u, 0.55 * u)),
                                                ip(a + cv::Point2d(-d * 0.3 * u, 0.55 * u))};
            cv::fillConvexPoly(page, tri, ink, cv::LINE_AA);
            cv::fillConvexPoly(sil, tri, 255);
        }
    }
    // Body and head: outlines with paper (or colour) inside.
    const cv::Point bodyC = ip(P(0, 4.5));
    const cv::Size bodyAx(static_cast<int>(1.2 * u), static_cast<int>(1.75 * u));
    const cv::Point headC = ip(P(0, 1.0));
    const int headR = static_cast<int>(std::lround(1.0 * u));
    cv::line(sil, ip(P(0, 1.8)), ip(P(0, 2.9)), 255, limb);
    cv::line(page, ip(P(0, 1.8)), ip(P(0, 2.9)), ink, limb, cv::LINE_AA);
    cv::ellipse(sil, bodyC, bodyAx, 0, 0, 360, 255, cv::FILLED);
    cv::circle(sil, headC, headR, 255, cv::FILLED);
    const cv::Scalar inside =
        s.filled
            ? s.fill
            : cv::Scalar(page(ip(P(0, -0.5)))[0], page(ip(P(0, -0.5)))[1], page(ip(P(0, -0.5)))[2]);
    cv::ellipse(page, bodyC, bodyAx, 0, 0, 360, inside, cv::FILLED, cv::LINE_AA);
    cv::ellipse(page, bodyC, bodyAx, 0, 0, 360, ink, s.stroke, cv::LINE_AA);
    cv::circle(page, headC, headR, s.filled ? s.fill : inside, cv::FILLED, cv::LINE_AA);
    cv::circle(page, headC, headR, ink, s.stroke, cv::LINE_AA);
    t.mask = sil;

    if (s.face) {
        const double shift = 0.35 * s.faceDir;
        const int er = std::max(2, static_cast<int>(std::lround(0.13 * u)));
        const cv::Point2d eyeL = P(-0.35 + shift, 0.7), eyeR = P(0.35 + shift, 0.7);
        for (const auto& e : {eyeL, eyeR}) {
            if (s.pupils) {
                cv::circle(page, ip(e), 2 * er, ink, std::max(2, s.stroke / 2), cv::LINE_AA);
                cv::circle(page, ip(e), er, ink, cv::FILLED, cv::LINE_AA);
            } else {
                cv::circle(page, ip(e), er, ink, cv::FILLED, cv::LINE_AA);
            }
        }
        const int eb = s.pupils ? 2 * er + s.stroke : er;
        t.leftEye = cv::Rect(ip(eyeL) - cv::Point(eb, eb), cv::Size(2 * eb + 1, 2 * eb + 1));
        t.rightEye = cv::Rect(ip(eyeR) - cv::Point(eb, eb), cv::Size(2 * eb + 1, 2 * eb + 1));
        const cv::Point2d m = P(shift, 1.45);
        const cv::Size ax(static_cast<int>(0.32 * u), static_cast<int>(0.12 * u));
        cv::ellipse(page, ip(m), ax, 0, 0, 180, ink, std::max(2, s.stroke - 1), cv::LINE_AA);
        t.mouth = cv::Rect(ip(m) - cv::Point(ax.width, 2), cv::Size(2 * ax.width, ax.height + 4));
        if (s.faceDir != 0) {
            // A nose pointing to the side the face looks to.
            const cv::Point2d n0 = P(shift + 0.1 * s.faceDir, 1.0);
            const std::vector<cv::Point> nose = {
                ip(n0 + cv::Point2d(0, -0.2 * u)),
                ip(n0 + cv::Point2d(s.faceDir * 0.35 * u, 0.12 * u)),
                ip(n0 + cv::Point2d(0, 0.15 * u))};
            cv::polylines(page, nose, false, ink, std::max(2, s.stroke - 1), cv::LINE_AA);
            t.nose = cv::boundingRect(nose);
        }
    }
    return t;
}

struct PhotoSpec {
    cv::Size size{1600, 1200};
    // Where the page's TL, TR, BR, BL corners land in the photo.
    std::array<cv::Point2f, 4> corners{cv::Point2f(420, 140), cv::Point2f(1180, 190),
                                       cv::Point2f(1230, 1100), cv::Point2f(360, 1060)};
    double lightGradient = 0.35;  // brightness falls by this fraction across the photo
    bool shadow = true;
    bool hand = false;   // a hand over the page's left edge
    double noise = 3.0;  // grey levels
    unsigned seed = 1;
};

// The page on a wooden table, photographed. `pageToPhoto` (optional) receives the homography.
inline cv::Mat3b renderPhoto(const cv::Mat3b& page, const PhotoSpec& s,
                             cv::Matx33d* pageToPhoto = nullptr) {
    std::mt19937 rng(s.seed);
    std::normal_distribution<float> gauss(0.f, 1.f);
    cv::Mat3b photo(s.size);
    // Wood: brown with grain stripes.
    for (int y = 0; y < photo.rows; ++y) {
        for (int x = 0; x < photo.cols; ++x) {
            const double g = 0.5 + 0.5 * std::sin(0.05 * y + 3.0 * std::sin(0.004 * x));
            photo(y, x) = cv::Vec3b(static_cast<std::uint8_t>(40 + 25 * g),
                                    static_cast<std::uint8_t>(80 + 35 * g),
                                    static_cast<std::uint8_t>(130 + 40 * g));
        }
    }
    const std::vector<cv::Point2f> src = {
        {0.f, 0.f},
        {static_cast<float>(page.cols), 0.f},
        {static_cast<float>(page.cols), static_cast<float>(page.rows)},
        {0.f, static_cast<float>(page.rows)}};
    const std::vector<cv::Point2f> dst(s.corners.begin(), s.corners.end());
    const cv::Mat h = cv::getPerspectiveTransform(src, dst);
    if (pageToPhoto) {
        *pageToPhoto = cv::Matx33d(h);
    }
    cv::warpPerspective(page, photo, h, s.size, cv::INTER_AREA, cv::BORDER_TRANSPARENT);
    if (s.hand) {
        const cv::Point2f c = (s.corners[0] + s.corners[3]) * 0.5f;
        cv::ellipse(photo, cv::Point(static_cast<int>(c.x) - 40, static_cast<int>(c.y)),
                    cv::Size(140, 70), 10, 0, 360, cv::Scalar(120, 150, 215), cv::FILLED,
                    cv::LINE_AA);
    }
    cv::Mat3f f;
    photo.convertTo(f, CV_32F);
    for (int y = 0; y < f.rows; ++y) {
        for (int x = 0; x < f.cols; ++x) {
            double k = 1.0 - s.lightGradient * (x + 0.5 * y) / (f.cols + 0.5 * f.rows);
            if (s.shadow) {
                const double dx = (x - 0.75 * f.cols) / (0.25 * f.cols),
                             dy = (y - 0.8 * f.rows) / (0.3 * f.rows);
                k *= 1.0 - 0.4 * std::exp(-(dx * dx + dy * dy));
            }
            for (int c = 0; c < 3; ++c) {
                f(y, x)[c] = static_cast<float>(f(y, x)[c] * k + s.noise * gauss(rng));
            }
        }
    }
    f.convertTo(photo, CV_8U);
    return photo;
}

// A tangle of random strokes in the middle of a page.
inline cv::Mat3b scribble(cv::Size size, unsigned seed, int strokes = 80) {
    cv::Mat3b page = blankPage(size);
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> ux(0.3 * size.width, 0.7 * size.width);
    std::uniform_real_distribution<double> uy(0.3 * size.height, 0.7 * size.height);
    cv::Point p(static_cast<int>(ux(rng)), static_cast<int>(uy(rng)));
    for (int i = 0; i < strokes; ++i) {
        const cv::Point q(static_cast<int>(ux(rng)), static_cast<int>(uy(rng)));
        cv::line(page, p, q, cv::Scalar(50, 50, 50), 3, cv::LINE_AA);
        p = q;
    }
    return page;
}

}  // namespace puppet::testing
