#include "Drawing.hpp"

#include <cmath>
#include <numbers>
#include <vector>

#include <opencv2/imgproc.hpp>

#include "Brush.hpp"

namespace puppet::demo {

namespace {

constexpr double kPi = std::numbers::pi;
using P = cv::Point2d;

// Layout on a 1131 x 1600 reference page (y down); scaled to the requested width.
struct Layout {
    double s;
    P operator()(double x, double y) const { return {x * s, y * s}; }
    double operator()(double v) const { return v * s; }
};

Ink marker(cv::Vec3d rgb, double width) {
    return {rgb, Medium::Marker, width, 0.96};
}
Ink crayon(cv::Vec3d rgb, double width) {
    return {rgb, Medium::Crayon, width, 0.85};
}

const cv::Vec3d kOutline{38, 34, 48};
const cv::Vec3d kSkin{250, 196, 150};
const cv::Vec3d kDress{72, 132, 224};
const cv::Vec3d kHair{150, 82, 34};
const cv::Vec3d kShoe{196, 40, 52};
const cv::Vec3d kStripe{232, 64, 70};
const cv::Vec3d kCheek{244, 128, 150};
const cv::Vec3d kMouth{214, 52, 64};
const cv::Vec3d kSun{252, 196, 40};
const cv::Vec3d kSunRay{246, 140, 30};
const cv::Vec3d kButton{250, 214, 60};

}  // namespace

cv::Mat3b drawPage(int width, std::uint32_t seed) {
    return drawFigure(width, seed).page;
}

DemoFigure drawFigure(int width, std::uint32_t seed) {
    const Layout L{width / 1131.0};
    const cv::Size size(width, static_cast<int>(std::lround(1600 * L.s)));
    DemoFigure fig;
    fig.figure = cv::Mat1b(size, 0);
    fig.mouth = cv::Mat1b(size, 0);
    fig.nose = cv::Mat1b(size, 0);
    Paper paper = makePaper(size, seed);
    Brush brush(paper, seed * 2654435761u + 1);
    Rng rng(seed + 99);
    const double line = L(9);

    bool collecting = true;  // shapes belong to the figure until the sun
    // Each shape paints over what lies behind it, then is coloured in with crayon.
    auto shape = [&](const std::vector<P>& outline, cv::Vec3d fill, double angle, double spacing,
                     double crayonWidth, Medium medium = Medium::Crayon, bool zigzag = true) {
        const cv::Mat1b mask = fillMask(size, outline);
        if (collecting) {
            fig.figure |= mask;
        }
        brush.erase(mask);
        Ink ink = crayon(fill, L(crayonWidth));
        if (medium == Medium::Marker) {
            ink = marker(fill, L(crayonWidth));
        }
        brush.hatch(mask, ink, angle, L(spacing), L(2.5), zigzag);
    };
    auto outline = [&](const std::vector<P>& pts, bool closed, double w = 9, double wobble = 2.5) {
        brush.stroke(pts, marker(kOutline, L(w)), L(wobble), closed);
    };

    // Legs with striped stockings (under the dress and the shoes).
    const std::vector<P> legL = sausage({L(508, 985), L(500, 1120), L(494, 1248)}, L(27));
    const std::vector<P> legR = sausage({L(624, 985), L(632, 1120), L(638, 1248)}, L(27));
    for (const auto* leg : {&legL, &legR}) {
        shape(*leg, {252, 238, 226}, 0.1, 5, 6);
        brush.hatch(fillMask(size, *leg), crayon(kStripe, L(11)), 0.05, L(22), L(2.5), false);
        outline(*leg, true);
    }
    // Shoes pointing outward: the drawing-left foot to the left, the right one to the right.
    const auto shoeL = wobblyEllipse(L(468, 1268), L(62), L(30), -0.08, 0.05, rng);
    const auto shoeR = wobblyEllipse(L(664, 1268), L(62), L(30), 0.08, 0.05, rng);
    for (const auto* shoe : {&shoeL, &shoeR}) {
        shape(*shoe, kShoe, 0.7, 5, 7);
        outline(*shoe, true);
    }
    // Arms out to the sides, round hands.
    const std::vector<P> armL =
        sausage({L(486, 642), L(420, 690), L(372, 742), L(318, 830)}, L(24));
    const std::vector<P> armR =
        sausage({L(646, 642), L(712, 690), L(760, 742), L(814, 830)}, L(24));
    for (const auto* arm : {&armL, &armR}) {
        shape(*arm, kSkin, -0.6, 5, 7);
        outline(*arm, true);
    }
    const auto handL = wobblyEllipse(L(300, 862), L(36), L(34), 0.3, 0.06, rng);
    const auto handR = wobblyEllipse(L(832, 862), L(36), L(34), -0.3, 0.06, rng);
    for (const auto* hand : {&handL, &handR}) {
        shape(*hand, kSkin, 0.4, 5, 7);
        outline(*hand, true);
    }
    // The dress: a wide triangle with rounded corners and a scalloped hem.
    std::vector<P> dress = {L(566, 596), L(640, 606), L(668, 628),
                            L(694, 760), L(724, 900), L(752, 1004)};
    for (int i = 0; i <= 8; ++i) {  // hem scallops, right to left
        const double x = 752 - (752 - 380) * i / 8.0;
        dress.push_back(L(x, i % 2 == 0 ? 1012 : 1030));
    }
    dress.insert(dress.end(), {L(408, 900), L(438, 760), L(464, 628), L(492, 606)});
    shape(dress, kDress, 0.9, 6, 7);
    outline(dress, true, 10);
    // A heart and three buttons on the dress.
    std::vector<P> heart;
    for (int i = 0; i < 40; ++i) {
        const double t = 2 * kPi * i / 40;
        const double hx = 16 * std::pow(std::sin(t), 3);
        const double hy =
            -(13 * std::cos(t) - 5 * std::cos(2 * t) - 2 * std::cos(3 * t) - std::cos(4 * t));
        heart.push_back(L(520 + hx * 2.1, 860 + hy * 2.1));
    }
    shape(heart, kMouth, 0.3, 4, 6);
    outline(heart, true, 6, 1.0);
    for (int i = 0; i < 3; ++i) {
        const auto b = wobblyEllipse(L(566, 680 + 62 * i), L(13), L(13), 0, 0.05, rng, 20);
        shape(b, kButton, 0.2, 3, 5);
        outline(b, true, 5, 0.8);
    }
    // Neck and head.
    const std::vector<P> neck = sausage({L(566, 548), L(566, 612)}, L(24));
    shape(neck, kSkin, 1.2, 5, 7);
    outline(neck, true, 8);
    const auto head = wobblyEllipse(L(566, 428), L(152), L(142), 0.02, 0.035, rng, 64);
    shape(head, kSkin, -0.35, 5, 7);
    // Hair: a crayon cap over the top of the head and curls peeking out at the sides.
    std::vector<P> cap;
    for (int i = 0; i <= 24; ++i) {
        const double t = kPi + kPi * i / 24;
        cap.push_back(L(566 + 156 * std::cos(t), 420 + 146 * std::sin(t)));
    }
    for (int i = 0; i <= 10; ++i) {  // fringe, right to left, wavy
        const double x = 700 - 268 * i / 10.0;
        cap.push_back(L(x, (i % 2 == 0 ? 352 : 372) - 40 * std::sin(kPi * i / 10)));
    }
    shape(cap, kHair, 1.1, 4, 8);
    for (int side : {-1, 1}) {
        for (int k = 0; k < 3; ++k) {
            const double cx = 566 + side * (150 + 6 * k), cy = 360 + 46 * k;
            const auto curl = wobblyEllipse(L(cx, cy), L(24), L(20), 0, 0.1, rng, 18);
            shape(curl, kHair, 0.5, 4, 8);
            outline(curl, true, 7, 1.0);
        }
    }
    outline(head, true, 10);
    outline(cap, false, 6, 1.5);
    // Face: eyes with pupils looking at you, a nose, an open smile and rosy cheeks.
    for (int side : {-1, 1}) {
        const P c = L(566 + side * 56, 420);
        const auto white = wobblyEllipse(c, L(27), L(31), 0, 0.04, rng, 28);
        const std::size_t e = side < 0 ? 0 : 1;
        fig.eyes[e] = fillMask(size, white);
        shape(white, {255, 255, 255}, 0.2, 3, 4);
        outline(white, true, 6, 1.0);
        const auto pupil = wobblyEllipse(c + L(-side * 3, 7), L(14), L(15), 0, 0.05, rng, 20);
        fig.pupils[e] = fillMask(size, pupil);
        brush.fill(fig.pupils[e], marker({30, 26, 40}, L(6)));
        const auto glint = wobblyEllipse(c + L(-side * 3 - 5, 1), L(4.5), L(4.5), 0, 0.0, rng, 10);
        brush.erase(fillMask(size, glint));
        const auto cheek = wobblyEllipse(L(566 + side * 100, 492), L(30), L(20), 0, 0.08, rng, 24);
        shape(cheek, kCheek, 0.6 * side, 5, 7);
    }
    const std::vector<P> noseLine = {L(572, 440), L(562, 470), L(556, 484), L(574, 488)};
    outline(noseLine, false, 6, 1.0);
    std::vector<P> mouth;
    for (int i = 0; i <= 12; ++i) {  // a wide grin: both lips curve up at the corners
        const double t = i / 12.0;
        mouth.push_back(L(506 + 120 * t, 500 + 16 * std::sin(kPi * t)));
    }
    for (int i = 11; i >= 1; --i) {
        const double t = i / 12.0;
        mouth.push_back(L(506 + 120 * t, 500 + 50 * std::pow(std::sin(kPi * t), 0.8)));
    }
    shape(mouth, kMouth, 0.2, 4, 6);
    outline(mouth, true, 7, 1.2);
    // Part masks take their outlines (half a line each side).
    {
        const int k = 2 * static_cast<int>(std::lround(L(3.5))) + 1;
        const cv::Mat se = cv::getStructuringElement(cv::MORPH_ELLIPSE, {k, k});
        for (auto& m : fig.eyes) {
            cv::dilate(m, m, se);
        }
        cv::dilate(fillMask(size, mouth), fig.mouth, se);
        std::vector<cv::Point> pts;
        for (const P& p : noseLine) {
            pts.emplace_back(static_cast<int>(std::lround(p.x)),
                             static_cast<int>(std::lround(p.y)));
        }
        cv::polylines(fig.nose, pts, false, 255, static_cast<int>(std::lround(L(10))), cv::LINE_8);
    }
    // The silhouette: every shape so far, grown by half an outline.
    const cv::Mat1b shapes = fig.figure.clone();
    {
        const int k = 2 * static_cast<int>(std::lround(L(5))) + 1;
        cv::dilate(shapes, fig.figure, cv::getStructuringElement(cv::MORPH_ELLIPSE, {k, k}));
        cv::Mat1b above(size, 0);
        above(cv::Rect(0, 0, size.width, static_cast<int>(std::lround(L(576))))).setTo(255);
        fig.head = fig.figure & above;
        collecting = false;
    }
    // The sun in the corner (another mark on the page: the figure is the big one).
    const auto sun = wobblyEllipse(L(966, 176), L(64), L(62), 0, 0.05, rng, 36);
    shape(sun, kSun, 0.6, 5, 8);
    brush.stroke(std::vector<P>(sun.begin(), sun.end()), crayon(kSunRay, L(8)), L(2), true);
    for (int i = 0; i < 10; ++i) {
        const double a = 2 * kPi * i / 10 + 0.2;
        brush.stroke({L(966 + 86 * std::cos(a), 176 + 84 * std::sin(a)),
                      L(966 + 128 * std::cos(a), 176 + 124 * std::sin(a))},
                     crayon(kSunRay, L(9)), L(1.5));
    }
    // The artist's name in wobbly capitals, bottom right.
    const cv::Vec3d kName{120, 70, 170};
    const double nx = 820, ny = 1420, lw = 40, lh = 56;
    auto letter = [&](double x0, std::initializer_list<std::pair<double, double>> pts) {
        std::vector<P> stroke;
        for (const auto& [u, v] : pts) {
            stroke.push_back(L(x0 + u * lw, ny + v * lh));
        }
        brush.stroke(stroke, crayon(kName, L(8)), L(1.2));
    };
    letter(nx, {{0, 1}, {0.05, 0}, {0.5, 0.62}, {0.95, 0}, {1, 1}});  // M
    letter(nx + 58, {{0.3, 0}, {0.3, 1}});                            // I
    letter(nx + 84, {{0, 1}, {0.5, 0}, {1, 1}});                      // A
    letter(nx + 84, {{0.22, 0.62}, {0.8, 0.6}});
    (void)line;

    // Joints as the predecessor annotates them (the figure's own left is on the drawing's right).
    const double joints[16][2] = {
        {566, 985}, {566, 985},  {566, 700},  {566, 588},  // root, hip, torso, neck
        {486, 642}, {372, 742},  {300, 862},               // right shoulder, elbow, hand
        {646, 642}, {760, 742},  {832, 862},               // left shoulder, elbow, hand
        {508, 985}, {500, 1120}, {494, 1248},              // right hip, knee, foot
        {624, 985}, {632, 1120}, {638, 1248}};             // left hip, knee, foot
    for (std::size_t j = 0; j < 16; ++j) {
        fig.joints[j] = L(joints[j][0], joints[j][1]);
    }

    cv::Mat3b& out = fig.page;
    out.create(size);
    for (int y = 0; y < size.height; ++y) {
        for (int x = 0; x < size.width; ++x) {
            const cv::Vec3f c = paper.color(y, x);
            out(y, x) = cv::Vec3b(cv::saturate_cast<std::uint8_t>(c[0] * 255.0f),
                                  cv::saturate_cast<std::uint8_t>(c[1] * 255.0f),
                                  cv::saturate_cast<std::uint8_t>(c[2] * 255.0f));
        }
    }
    return fig;
}

cv::Mat3b photograph(const cv::Mat3b& page, cv::Size photo, std::uint32_t seed) {
    Rng rng(seed ^ 0x5eedu);
    const auto wseed = static_cast<std::uint32_t>(rng.next());
    // The table: warm wood, planks along x with grain and rings.
    cv::Mat3f img(photo);
    for (int y = 0; y < photo.height; ++y) {
        for (int x = 0; x < photo.width; ++x) {
            const int plank = y / 180;
            const double g = noise2(x / 90.0, y / 7.0 + plank * 13.0, wseed);
            const double ring =
                0.5 + 0.5 * std::sin((x / 37.0 + 6 * noise2(x / 300.0, y / 60.0, wseed + 1)));
            const double seam = (y % 180) < 3 ? 0.55 : 1.0;
            const double v = seam * (0.78 + 0.12 * g + 0.08 * ring) *
                             (0.92 + 0.08 * noise2(plank, 0, wseed + 2));
            img(y, x) = cv::Vec3f(static_cast<float>(0.20 * v), static_cast<float>(0.36 * v),
                                  static_cast<float>(0.56 * v));
        }
    }
    // Where the page lands: centred, turned a little, its far (top) edge slightly narrower.
    const double h = photo.height * 0.86, w = h * page.cols / page.rows;
    const cv::Point2d c(photo.width * 0.5 + rng.range(-30, 30),
                        photo.height * 0.5 + rng.range(-10, 10));
    const double rot = rng.range(0.04, 0.07) * (rng.uniform() < 0.5 ? -1 : 1);
    const double taper = 0.035;
    std::vector<cv::Point2d> corners = {{-w / 2 * (1 - taper), -h / 2},
                                        {w / 2 * (1 - taper), -h / 2},
                                        {w / 2, h / 2},
                                        {-w / 2, h / 2}};
    std::vector<cv::Point2f> dst;
    for (const auto& p : corners) {
        dst.emplace_back(static_cast<float>(c.x + std::cos(rot) * p.x - std::sin(rot) * p.y),
                         static_cast<float>(c.y + std::sin(rot) * p.x + std::cos(rot) * p.y));
    }
    const std::vector<cv::Point2f> src = {
        {0, 0},
        {static_cast<float>(page.cols), 0},
        {static_cast<float>(page.cols), static_cast<float>(page.rows)},
        {0, static_cast<float>(page.rows)}};
    const cv::Mat H = cv::getPerspectiveTransform(src, dst);
    // Soft shadow under the page.
    cv::Mat1f shadow(photo, 0.0f);
    std::vector<cv::Point> poly;
    for (const auto& p : dst) {
        poly.emplace_back(static_cast<int>(p.x + 10), static_cast<int>(p.y + 14));
    }
    cv::fillConvexPoly(shadow, poly, 1.0);
    cv::GaussianBlur(shadow, shadow, {0, 0}, 13);
    cv::Mat3f pageF, warped;
    page.convertTo(pageF, CV_32FC3, 1.0 / 255.0);
    cv::warpPerspective(pageF, warped, H, photo, cv::INTER_CUBIC, cv::BORDER_CONSTANT);
    cv::Mat1f cover(page.size(), 1.0f), coverW;
    cv::warpPerspective(cover, coverW, H, photo, cv::INTER_LINEAR, cv::BORDER_CONSTANT);
    // Light: brighter at the top left, a vignette, a slightly warm lamp; then lens and sensor.
    for (int y = 0; y < photo.height; ++y) {
        for (int x = 0; x < photo.width; ++x) {
            const float a = coverW(y, x);
            cv::Vec3f v = img(y, x) * (1.0f - 0.45f * shadow(y, x));
            v = v * (1 - a) + warped(y, x) * a;
            const double u = static_cast<double>(x) / photo.width,
                         t = static_cast<double>(y) / photo.height;
            const double light = 1.04 - 0.16 * (0.6 * u + 0.4 * t) -
                                 0.22 * (std::pow(u - 0.5, 2) + std::pow(t - 0.5, 2));
            img(y, x) =
                cv::Vec3f(static_cast<float>(v[0] * light * 0.97), static_cast<float>(v[1] * light),
                          static_cast<float>(v[2] * light * 1.02));
        }
    }
    cv::GaussianBlur(img, img, {0, 0}, 0.7);
    cv::Mat3b out(photo);
    for (int y = 0; y < photo.height; ++y) {
        for (int x = 0; x < photo.width; ++x) {
            const cv::Vec3f v = img(y, x);
            cv::Vec3b& o = out(y, x);
            for (int ch = 0; ch < 3; ++ch) {
                const double n = (rng.uniform() + rng.uniform() + rng.uniform() - 1.5) * 3.0;
                o[ch] = cv::saturate_cast<std::uint8_t>(v[ch] * 255.0 + n);
            }
        }
    }
    return out;
}

}  // namespace puppet::demo
