#include <cmath>
#include <initializer_list>
#include <vector>

#include <opencv2/imgproc.hpp>

#include <puppet/firmware/Pictures.hpp>

namespace puppet::firmware {

namespace {

constexpr int kSuper = 3;  // supersampling factor: drawn large, then area-averaged down

// Drawing in unit coordinates ([0, 1] across the width; y down) on a supersampled canvas.
class Pen {
public:
    Pen(cv::Mat& canvas, double unit) : m_(canvas), u_(unit) {}

    cv::Point p(double x, double y) const {
        return {static_cast<int>(std::lround(x * u_ * 16)),
                static_cast<int>(std::lround(y * u_ * 16))};
    }
    int len(double v) const { return std::max(1, static_cast<int>(std::lround(v * u_))); }

    void line(double x0, double y0, double x1, double y1, double w, const cv::Scalar& c) {
        cv::line(m_, p(x0, y0), p(x1, y1), c, len(w), cv::LINE_AA, 4);
    }
    void polyline(std::initializer_list<cv::Point2d> pts, double w, const cv::Scalar& c,
                  bool closed = false) {
        std::vector<cv::Point> v;
        for (const auto& q : pts) {
            v.push_back(p(q.x, q.y));
        }
        const cv::Point* data = v.data();
        const int n = static_cast<int>(v.size());
        cv::polylines(m_, &data, &n, 1, closed, c, len(w), cv::LINE_AA, 4);
    }
    void fill(std::initializer_list<cv::Point2d> pts, const cv::Scalar& c) {
        std::vector<cv::Point> v;
        for (const auto& q : pts) {
            v.push_back(p(q.x, q.y));
        }
        cv::fillPoly(m_, std::vector<std::vector<cv::Point>>{v}, c, cv::LINE_AA, 4);
    }
    void fillPts(const std::vector<cv::Point2d>& pts, const cv::Scalar& c) {
        std::vector<cv::Point> v;
        for (const auto& q : pts) {
            v.push_back(p(q.x, q.y));
        }
        cv::fillPoly(m_, std::vector<std::vector<cv::Point>>{v}, c, cv::LINE_AA, 4);
    }
    void circle(double x, double y, double r, const cv::Scalar& c, double w = -1) {
        cv::circle(m_, p(x, y), static_cast<int>(std::lround(r * u_ * 16)), c,
                   w < 0 ? cv::FILLED : len(w), cv::LINE_AA, 4);
    }
    void arc(double x, double y, double r, double a0, double a1, double w, const cv::Scalar& c) {
        const int rr = static_cast<int>(std::lround(r * u_ * 16));
        cv::ellipse(m_, p(x, y), {rr, rr}, 0, a0, a1, c, len(w), cv::LINE_AA, 4);
    }
    void rrect(double x, double y, double w, double h, double r, const cv::Scalar& c) {
        fill({{x + r, y},
              {x + w - r, y},
              {x + w, y + r},
              {x + w, y + h - r},
              {x + w - r, y + h},
              {x + r, y + h},
              {x, y + h - r},
              {x, y + r}},
             c);
        circle(x + r, y + r, r, c);
        circle(x + w - r, y + r, r, c);
        circle(x + r, y + h - r, r, c);
        circle(x + w - r, y + h - r, r, c);
        fill({{x + r, y}, {x + w - r, y}, {x + w - r, y + h}, {x + r, y + h}}, c);
        fill({{x, y + r}, {x + w, y + r}, {x + w, y + h - r}, {x, y + h - r}}, c);
    }
    // A child's stick figure: head at (x, y - 0.5 h), feet at y + 0.5 h.
    void person(double x, double y, double h, double w, const cv::Scalar& c, double armLift = 0,
                bool smile = false, const cv::Scalar& face = {}) {
        const double head = 0.14 * h;
        const double top = y - 0.5 * h;
        circle(x, top + head, head, c, w);
        const double neck = top + 2 * head;
        const double hip = y + 0.08 * h;
        line(x, neck, x, hip, w, c);
        const double sh = neck + 0.1 * h;
        line(x, sh, x - 0.26 * h, sh + (0.16 - armLift) * h, w, c);
        line(x, sh, x + 0.26 * h, sh + (0.16 - armLift) * h, w, c);
        line(x, hip, x - 0.16 * h, y + 0.5 * h, w, c);
        line(x, hip, x + 0.16 * h, y + 0.5 * h, w, c);
        if (smile) {
            circle(x - 0.05 * h, top + head * 0.85, 0.018 * h, face);
            circle(x + 0.05 * h, top + head * 0.85, 0.018 * h, face);
            arc(x, top + head * 1.05, 0.06 * h, 20, 160, w * 0.6, face);
        }
    }
    // A sheet of paper with a folded corner.
    void sheet(double x, double y, double w, double h, const cv::Scalar& paper,
               const cv::Scalar& edge, double ew) {
        const double f = 0.22 * std::min(w, h);
        fill({{x, y}, {x + w - f, y}, {x + w, y + f}, {x + w, y + h}, {x, y + h}}, paper);
        polyline({{x, y}, {x + w - f, y}, {x + w, y + f}, {x + w, y + h}, {x, y + h}}, ew, edge,
                 true);
        polyline({{x + w - f, y}, {x + w - f, y + f}, {x + w, y + f}}, ew, edge);
    }
    void camera(double x, double y, double w, const cv::Scalar& body, const cv::Scalar& lens) {
        const double h = 0.62 * w;
        rrect(x, y + 0.12 * w, w, h, 0.1 * w, body);
        fill({{x + 0.28 * w, y + 0.14 * w},
              {x + 0.36 * w, y},
              {x + 0.64 * w, y},
              {x + 0.72 * w, y + 0.14 * w}},
             body);
        circle(x + 0.5 * w, y + 0.12 * w + 0.5 * h, 0.2 * w, lens);
        circle(x + 0.5 * w, y + 0.12 * w + 0.5 * h, 0.11 * w, body);
    }

private:
    cv::Mat& m_;
    double u_;
};

const cv::Scalar kOn(255);  // icon masks: 255 = shape

cv::Mat4b maskToIcon(const cv::Mat1b& big, int size) {
    cv::Mat1b small;
    cv::resize(big, small, {size, size}, 0, 0, cv::INTER_AREA);
    cv::Mat4b out(size, size, cv::Vec4b(255, 255, 255, 0));
    for (int y = 0; y < size; ++y) {
        for (int x = 0; x < size; ++x) {
            out(y, x)[3] = small(y, x);
        }
    }
    return out;
}

void drawIcon(Icon icon, cv::Mat1b& m, double u) {
    Pen pen(m, u);
    const double w = 0.09;  // stroke width of line icons
    switch (icon) {
        case Icon::White:
            m.setTo(255);
            break;
        case Icon::Disc:
            pen.circle(0.5, 0.5, 0.48, kOn);
            break;
        case Icon::Ring:
            pen.circle(0.5, 0.5, 0.44, kOn, 0.07);
            break;
        case Icon::Play:
            pen.fill({{0.3, 0.18}, {0.84, 0.5}, {0.3, 0.82}}, kOn);
            break;
        case Icon::Next:
            pen.fill({{0.12, 0.22}, {0.5, 0.5}, {0.12, 0.78}}, kOn);
            pen.fill({{0.48, 0.22}, {0.86, 0.5}, {0.48, 0.78}}, kOn);
            break;
        case Icon::Turn:
            pen.arc(0.5, 0.52, 0.3, 200, 480, w, kOn);
            pen.fill({{0.62, 0.06}, {0.86, 0.23}, {0.6, 0.36}}, kOn);
            break;
        case Icon::Camera:
            pen.camera(0.1, 0.14, 0.8, kOn, cv::Scalar(0));
            break;
        case Icon::Sheet:
            pen.sheet(0.2, 0.08, 0.6, 0.84, kOn, kOn, 0.02);
            pen.person(0.5, 0.52, 0.5, 0.045, cv::Scalar(0), 0.1);
            break;
        case Icon::Hand:
            // A hand seen from the side, its index finger pointing left (press here).
            pen.rrect(0.06, 0.4, 0.5, 0.14, 0.07, kOn);   // index finger
            pen.rrect(0.36, 0.38, 0.5, 0.42, 0.14, kOn);  // palm and folded fingers
            pen.rrect(0.4, 0.26, 0.3, 0.14, 0.07, kOn);   // thumb on top
            pen.line(0.5, 0.6, 0.76, 0.6, 0.03, cv::Scalar(0));
            pen.line(0.5, 0.7, 0.76, 0.7, 0.03, cv::Scalar(0));
            break;
        case Icon::Check:
            pen.polyline({{0.18, 0.52}, {0.42, 0.76}, {0.84, 0.26}}, 0.13, kOn);
            break;
        case Icon::Cross:
            pen.line(0.22, 0.22, 0.78, 0.78, 0.13, kOn);
            pen.line(0.78, 0.22, 0.22, 0.78, 0.13, kOn);
            break;
        case Icon::Scissors:
            pen.circle(0.28, 0.74, 0.13, kOn, 0.07);
            pen.circle(0.72, 0.74, 0.13, kOn, 0.07);
            pen.line(0.36, 0.64, 0.7, 0.1, 0.07, kOn);
            pen.line(0.64, 0.64, 0.3, 0.1, 0.07, kOn);
            break;
        case Icon::Foot: {
            // A footprint: the sole and five toes.
            std::vector<cv::Point2d> sole;
            for (int i = 0; i < 24; ++i) {
                const double a = i * CV_PI / 12;
                const double rx = 0.17 + 0.04 * std::sin(a), ry = 0.3;
                sole.emplace_back(0.5 + rx * std::cos(a), 0.6 + ry * std::sin(a));
            }
            pen.fillPts(sole, kOn);
            const double toes[5][3] = {{0.33, 0.25, 0.07},
                                       {0.44, 0.18, 0.06},
                                       {0.54, 0.16, 0.055},
                                       {0.63, 0.19, 0.05},
                                       {0.7, 0.25, 0.045}};
            for (const auto& t : toes) {
                pen.circle(t[0], t[1], t[2], kOn);
            }
            break;
        }
        case Icon::Eye:
            pen.fill({{0.06, 0.5},
                      {0.28, 0.28},
                      {0.5, 0.22},
                      {0.72, 0.28},
                      {0.94, 0.5},
                      {0.72, 0.72},
                      {0.5, 0.78},
                      {0.28, 0.72}},
                     kOn);
            pen.circle(0.5, 0.5, 0.17, cv::Scalar(0));
            pen.circle(0.5, 0.5, 0.08, kOn);
            break;
        case Icon::ArrowLeft:
            pen.fill({{0.1, 0.5},
                      {0.46, 0.18},
                      {0.46, 0.36},
                      {0.9, 0.36},
                      {0.9, 0.64},
                      {0.46, 0.64},
                      {0.46, 0.82}},
                     kOn);
            break;
        case Icon::ArrowRight:
            pen.fill({{0.9, 0.5},
                      {0.54, 0.18},
                      {0.54, 0.36},
                      {0.1, 0.36},
                      {0.1, 0.64},
                      {0.54, 0.64},
                      {0.54, 0.82}},
                     kOn);
            break;
        case Icon::Undo:
            pen.arc(0.52, 0.56, 0.28, 180, 400, w, kOn);
            pen.fill({{0.08, 0.52}, {0.36, 0.52}, {0.22, 0.3}}, kOn);
            break;
        case Icon::Trash:
            pen.fill({{0.22, 0.3}, {0.78, 0.3}, {0.72, 0.9}, {0.28, 0.9}}, kOn);
            pen.rrect(0.14, 0.16, 0.72, 0.1, 0.04, kOn);
            pen.rrect(0.4, 0.08, 0.2, 0.1, 0.04, kOn);
            pen.line(0.4, 0.4, 0.42, 0.8, 0.05, cv::Scalar(0));
            pen.line(0.6, 0.4, 0.58, 0.8, 0.05, cv::Scalar(0));
            break;
        case Icon::Crosshair:
            pen.circle(0.5, 0.5, 0.3, kOn, 0.07);
            pen.line(0.5, 0.06, 0.5, 0.94, 0.06, kOn);
            pen.line(0.06, 0.5, 0.94, 0.5, 0.06, kOn);
            break;
        case Icon::Frame:
            for (double sx : {0.0, 1.0}) {
                for (double sy : {0.0, 1.0}) {
                    const double x = 0.1 + sx * 0.8, y = 0.14 + sy * 0.72;
                    const double dx = sx > 0 ? -0.22 : 0.22, dy = sy > 0 ? -0.22 : 0.22;
                    pen.polyline({{x + dx, y}, {x, y}, {x, y + dy}}, 0.08, kOn);
                }
            }
            pen.circle(0.5, 0.5, 0.14, kOn);
            break;
        case Icon::Lines:
            for (int i = 0; i < 4; ++i) {
                const double y = 0.2 + 0.2 * i;
                pen.line(0.16, y, i % 2 ? 0.66 : 0.84, y, 0.08, kOn);
            }
            break;
        case Icon::Back:
            pen.fill({{0.08, 0.42}, {0.4, 0.14}, {0.4, 0.7}}, kOn);
            pen.arc(0.4, 0.62, 0.3, 270, 450, 0.12, kOn);
            pen.line(0.4, 0.92, 0.3, 0.92, 0.12, kOn);
            break;
        case Icon::Film:
            pen.rrect(0.14, 0.08, 0.72, 0.84, 0.06, kOn);
            for (int i = 0; i < 5; ++i) {
                const double y = 0.14 + 0.16 * i;
                pen.rrect(0.19, y, 0.08, 0.08, 0.02, cv::Scalar(0));
                pen.rrect(0.73, y, 0.08, 0.08, 0.02, cv::Scalar(0));
            }
            pen.fill({{0.4, 0.34}, {0.64, 0.5}, {0.4, 0.66}}, cv::Scalar(0));
            break;
        case Icon::Star: {
            std::vector<cv::Point2d> pts;
            for (int i = 0; i < 10; ++i) {
                const double a = -CV_PI / 2 + i * CV_PI / 5;
                const double r = i % 2 ? 0.2 : 0.46;
                pts.emplace_back(0.5 + r * std::cos(a), 0.53 + r * std::sin(a));
            }
            pen.fillPts(pts, kOn);
            break;
        }
        case Icon::Gear: {
            std::vector<cv::Point2d> pts;
            for (int i = 0; i < 32; ++i) {
                const double a = i * CV_PI / 16;
                const double r = (i / 2) % 2 ? 0.32 : 0.44;
                pts.emplace_back(0.5 + r * std::cos(a), 0.5 + r * std::sin(a));
            }
            pen.fillPts(pts, kOn);
            pen.circle(0.5, 0.5, 0.14, cv::Scalar(0));
            break;
        }
        case Icon::Figure:
            pen.person(0.5, 0.5, 0.86, 0.08, kOn, 0.2);
            break;
        case Icon::Count:
            break;
    }
}

// --- problem cards --------------------------------------------------------------------------

const cv::Scalar kCard(246, 250, 255);  // BGR: warm paper
const cv::Scalar kInk(66, 45, 43);      // dark blue-grey ink
const cv::Scalar kPaper(255, 255, 255);
const cv::Scalar kSoft(200, 190, 186);
const cv::Scalar kRed(46, 87, 228);
const cv::Scalar kGreen(74, 178, 52);
const cv::Scalar kYellow(40, 196, 255);
const cv::Scalar kBlue(225, 125, 47);
const cv::Scalar kNight(96, 58, 46);

void drawProblem(ProblemKind kind, cv::Mat3b& m, double u, double aspect) {
    m.setTo(kCard);
    Pen pen(m, u);
    // Unit coordinates: x in [0, 1], y in [0, 1 / aspect].
    const double H = 1.0 / aspect;
    const double cy = H / 2;
    switch (kind) {
        case ProblemKind::NoFigure: {
            // An empty sheet, a pencil drawing a dotted figure on it.
            pen.sheet(0.3, cy - 0.28, 0.34, 0.52, kPaper, kInk, 0.012);
            for (int i = 0; i < 14; ++i) {
                const double a = i * CV_PI * 2 / 14;
                pen.circle(0.47 + 0.06 * std::cos(a), cy - 0.13 + 0.06 * std::sin(a), 0.008, kSoft);
            }
            for (int i = 0; i < 6; ++i) {
                pen.circle(0.47, cy - 0.05 + i * 0.035, 0.008, kSoft);
            }
            // The pencil.
            pen.fill({{0.68, cy + 0.16}, {0.86, cy - 0.12}, {0.9, cy - 0.09}, {0.72, cy + 0.19}},
                     kYellow);
            pen.fill({{0.68, cy + 0.16}, {0.72, cy + 0.19}, {0.66, cy + 0.23}}, kInk);
            pen.circle(0.88, cy - 0.105, 0.025, kRed);
            break;
        }
        case ProblemKind::TooDark: {
            // A dim sheet under a moon, then a bright sun: "more light".
            pen.rrect(0.06, 0.06, 0.4, H - 0.12, 0.04, kNight);
            pen.sheet(0.14, cy - 0.14, 0.24, 0.34, cv::Scalar(120, 110, 105), kInk, 0.01);
            pen.person(0.26, cy + 0.03, 0.2, 0.012, cv::Scalar(80, 70, 70));
            pen.circle(0.38, 0.14, 0.05, cv::Scalar(200, 230, 240));
            pen.circle(0.4, 0.13, 0.045, kNight);
            pen.fill({{0.5, cy - 0.04},
                      {0.56, cy - 0.04},
                      {0.56, cy - 0.08},
                      {0.62, cy},
                      {0.56, cy + 0.08},
                      {0.56, cy + 0.04},
                      {0.5, cy + 0.04}},
                     kInk);
            pen.sheet(0.68, cy - 0.14, 0.24, 0.34, kPaper, kInk, 0.01);
            pen.person(0.8, cy + 0.03, 0.2, 0.012, kInk, 0.15);
            for (int i = 0; i < 8; ++i) {
                const double a = i * CV_PI / 4;
                pen.line(0.86 + 0.06 * std::cos(a), 0.16 + 0.06 * std::sin(a),
                         0.86 + 0.09 * std::cos(a), 0.16 + 0.09 * std::sin(a), 0.012, kYellow);
            }
            pen.circle(0.86, 0.16, 0.04, kYellow);
            break;
        }
        case ProblemKind::Blurred: {
            // A shaky picture (the figure three times), then a steady one with a still hand.
            pen.sheet(0.08, cy - 0.2, 0.3, 0.42, kPaper, kInk, 0.01);
            for (double dx : {-0.018, 0.0, 0.018}) {
                pen.person(0.23 + dx, cy + 0.01, 0.26, 0.012, cv::Scalar(170, 150, 150));
            }
            pen.fill({{0.44, cy - 0.04},
                      {0.5, cy - 0.04},
                      {0.5, cy - 0.08},
                      {0.56, cy},
                      {0.5, cy + 0.08},
                      {0.5, cy + 0.04},
                      {0.44, cy + 0.04}},
                     kInk);
            pen.sheet(0.62, cy - 0.2, 0.3, 0.42, kPaper, kInk, 0.01);
            pen.person(0.77, cy + 0.01, 0.26, 0.014, kInk, 0.15, true, kInk);
            break;
        }
        case ProblemKind::TwoFigures: {
            // Two figures on one sheet; one is crossed out, one is circled in green.
            pen.sheet(0.2, cy - 0.24, 0.6, 0.46, kPaper, kInk, 0.012);
            pen.person(0.37, cy - 0.01, 0.28, 0.014, kInk, 0.1);
            pen.person(0.63, cy - 0.01, 0.28, 0.014, kSoft, 0.1);
            pen.circle(0.37, cy - 0.01, 0.17, kGreen, 0.012);
            pen.line(0.55, cy - 0.12, 0.71, cy + 0.1, 0.016, kRed);
            pen.line(0.71, cy - 0.12, 0.55, cy + 0.1, 0.016, kRed);
            break;
        }
        case ProblemKind::NoPage: {
            // The camera looks at an empty table; a sheet slides in.
            pen.camera(0.4, 0.04, 0.2, kInk, kBlue);
            pen.fill({{0.44, 0.2}, {0.56, 0.2}, {0.74, H - 0.1}, {0.26, H - 0.1}},
                     cv::Scalar(236, 240, 246));
            pen.rrect(0.2, H - 0.12, 0.6, 0.04, 0.01, cv::Scalar(120, 160, 200));
            pen.sheet(0.06, H - 0.3, 0.16, 0.18, kPaper, kInk, 0.01);
            pen.fill({{0.25, H - 0.22},
                      {0.31, H - 0.22},
                      {0.31, H - 0.26},
                      {0.37, H - 0.2},
                      {0.31, H - 0.14},
                      {0.31, H - 0.18},
                      {0.25, H - 0.18}},
                     kGreen);
            break;
        }
        case ProblemKind::CutOff: {
            // A frame with the sheet hanging out of it, an arrow back to the middle.
            pen.rrect(0.2, cy - 0.24, 0.44, 0.48, 0.02, cv::Scalar(236, 240, 246));
            pen.sheet(0.46, cy - 0.16, 0.34, 0.36, kPaper, kInk, 0.012);
            pen.person(0.63, cy + 0.02, 0.24, 0.012, kInk);
            for (double t = 0; t < 1.0; t += 0.08) {
                pen.line(0.2 + 0.44 * t, cy - 0.24, 0.2 + 0.44 * (t + 0.04), cy - 0.24, 0.01, kInk);
                pen.line(0.2 + 0.44 * t, cy + 0.24, 0.2 + 0.44 * (t + 0.04), cy + 0.24, 0.01, kInk);
            }
            pen.line(0.2, cy - 0.24, 0.2, cy + 0.24, 0.01, kInk);
            pen.line(0.64, cy - 0.24, 0.64, cy + 0.24, 0.01, kInk);
            pen.fill({{0.36, cy - 0.03}, {0.3, cy}, {0.36, cy + 0.03}}, kGreen);
            pen.line(0.36, cy, 0.44, cy, 0.02, kGreen);
            break;
        }
        case ProblemKind::CameraGone: {
            // The camera with its cable pulled out and a little spark.
            pen.camera(0.1, cy - 0.16, 0.3, kInk, kSoft);
            pen.line(0.4, cy, 0.5, cy, 0.025, kInk);
            pen.rrect(0.5, cy - 0.03, 0.05, 0.06, 0.01, kInk);
            pen.line(0.55, cy - 0.015, 0.58, cy - 0.015, 0.01, kInk);
            pen.line(0.55, cy + 0.015, 0.58, cy + 0.015, 0.01, kInk);
            pen.rrect(0.7, cy - 0.06, 0.08, 0.12, 0.02, kInk);
            pen.line(0.78, cy, 0.92, cy, 0.025, kInk);
            pen.line(0.63, cy - 0.08, 0.65, cy - 0.03, 0.01, kYellow);
            pen.line(0.66, cy - 0.09, 0.66, cy - 0.04, 0.01, kYellow);
            pen.line(0.69, cy - 0.08, 0.67, cy - 0.03, 0.01, kYellow);
            break;
        }
        case ProblemKind::DiskFull: {
            // A box overflowing with sheets.
            pen.fill({{0.3, cy - 0.02}, {0.7, cy - 0.02}, {0.66, cy + 0.26}, {0.34, cy + 0.26}},
                     cv::Scalar(90, 140, 190));
            for (int i = 0; i < 5; ++i) {
                const double x = 0.3 + 0.08 * i;
                pen.sheet(x, cy - 0.22 - 0.03 * (i % 2), 0.12, 0.2, kPaper, kInk, 0.008);
            }
            pen.sheet(0.76, cy + 0.1, 0.12, 0.16, kPaper, kInk, 0.008);
            pen.rrect(0.28, cy - 0.04, 0.44, 0.05, 0.01, cv::Scalar(70, 115, 165));
            break;
        }
        case ProblemKind::NotBiped: {
            // A many-legged bug next to a person with two arms and two legs.
            pen.circle(0.3, cy, 0.1, kSoft);
            pen.circle(0.3, cy - 0.13, 0.05, kSoft);
            for (int i = 0; i < 3; ++i) {
                const double y = cy - 0.05 + i * 0.05;
                pen.line(0.22, y, 0.1, y - 0.04 + i * 0.04, 0.012, kSoft);
                pen.line(0.38, y, 0.5, y - 0.04 + i * 0.04, 0.012, kSoft);
            }
            pen.fill({{0.54, cy - 0.03},
                      {0.6, cy - 0.03},
                      {0.6, cy - 0.07},
                      {0.66, cy},
                      {0.6, cy + 0.07},
                      {0.6, cy + 0.03},
                      {0.54, cy + 0.03}},
                     kInk);
            pen.person(0.8, cy + 0.01, 0.4, 0.016, kInk, 0.2, true, kInk);
            break;
        }
        case ProblemKind::Internal: {
            // A friendly face: nothing is the child's fault.
            pen.circle(0.5, cy, 0.18, kYellow);
            pen.circle(0.44, cy - 0.05, 0.02, kInk);
            pen.circle(0.56, cy - 0.05, 0.02, kInk);
            pen.arc(0.5, cy + 0.01, 0.09, 20, 160, 0.016, kInk);
            break;
        }
        case ProblemKind::Count:
            break;
    }
}

cv::Mat4b cardToPicture(const cv::Mat3b& big, int w, int h) {
    cv::Mat3b small;
    cv::resize(big, small, {w, h}, 0, 0, cv::INTER_AREA);
    // Rounded corners through alpha.
    cv::Mat1b alphaBig(h * kSuper, w * kSuper, std::uint8_t{0});
    Pen pen(alphaBig, static_cast<double>(w * kSuper));
    pen.rrect(0, 0, 1.0, static_cast<double>(h) / w, 0.05, cv::Scalar(255));
    cv::Mat1b alpha;
    cv::resize(alphaBig, alpha, {w, h}, 0, 0, cv::INTER_AREA);
    cv::Mat4b out(h, w);
    for (int y = 0; y < h; ++y) {
        for (int x = 0; x < w; ++x) {
            const cv::Vec3b c = small(y, x);
            out(y, x) = cv::Vec4b(c[0], c[1], c[2], alpha(y, x));
        }
    }
    return out;
}

}  // namespace

ProblemKind problemFor(const Error& e) {
    switch (e.refusal) {
        case Refusal::TooDark:
            return ProblemKind::TooDark;
        case Refusal::Blurred:
            return ProblemKind::Blurred;
        case Refusal::NoPage:
            return ProblemKind::NoPage;
        case Refusal::None:
            break;
    }
    switch (e.code) {
        case Errc::NoFigure:
            return ProblemKind::NoFigure;
        case Errc::BadImage:
            return ProblemKind::NoPage;
        case Errc::DeviceError:
            return ProblemKind::CameraGone;
        default:
            return ProblemKind::Internal;
    }
}

std::string_view name(Icon icon) {
    switch (icon) {
        case Icon::White:
            return "white";
        case Icon::Disc:
            return "disc";
        case Icon::Ring:
            return "ring";
        case Icon::Play:
            return "play";
        case Icon::Next:
            return "next";
        case Icon::Turn:
            return "turn";
        case Icon::Camera:
            return "camera";
        case Icon::Sheet:
            return "sheet";
        case Icon::Hand:
            return "hand";
        case Icon::Check:
            return "check";
        case Icon::Cross:
            return "cross";
        case Icon::Scissors:
            return "scissors";
        case Icon::Foot:
            return "foot";
        case Icon::Eye:
            return "eye";
        case Icon::ArrowLeft:
            return "arrow_left";
        case Icon::ArrowRight:
            return "arrow_right";
        case Icon::Undo:
            return "undo";
        case Icon::Trash:
            return "trash";
        case Icon::Crosshair:
            return "crosshair";
        case Icon::Frame:
            return "frame";
        case Icon::Lines:
            return "lines";
        case Icon::Back:
            return "back";
        case Icon::Film:
            return "film";
        case Icon::Star:
            return "star";
        case Icon::Gear:
            return "gear";
        case Icon::Figure:
            return "figure";
        case Icon::Count:
            break;
    }
    return "unknown";
}

std::string_view name(ProblemKind kind) {
    switch (kind) {
        case ProblemKind::NoFigure:
            return "no_figure";
        case ProblemKind::TooDark:
            return "too_dark";
        case ProblemKind::Blurred:
            return "blurred";
        case ProblemKind::TwoFigures:
            return "two_figures";
        case ProblemKind::NoPage:
            return "no_page";
        case ProblemKind::CutOff:
            return "page_cut_off";
        case ProblemKind::CameraGone:
            return "camera_gone";
        case ProblemKind::DiskFull:
            return "disk_full";
        case ProblemKind::NotBiped:
            return "not_biped";
        case ProblemKind::Internal:
            return "internal";
        case ProblemKind::Count:
            break;
    }
    return "unknown";
}

void PictureBook::bind(Picture& p, std::uint64_t key) {
    p.ref.key = key;
    p.ref.pixels = p.image.data;
    p.ref.width = p.image.cols;
    p.ref.height = p.image.rows;
    p.ref.stride = static_cast<int>(p.image.step[0]);
}

PictureBook::PictureBook(int iconPx, int cardW, int cardH) {
    const std::uint64_t key =
        scene::newTextureKeys(static_cast<std::uint32_t>(icons_.size() + problems_.size()));
    for (std::size_t i = 0; i < icons_.size(); ++i) {
        const auto icon = static_cast<Icon>(i);
        const int big = iconPx * kSuper;
        cv::Mat1b mask(big, big, std::uint8_t{0});
        drawIcon(icon, mask, big);
        icons_[i].image = icon == Icon::White ? cv::Mat4b(8, 8, cv::Vec4b(255, 255, 255, 255))
                                              : maskToIcon(mask, iconPx);
        bind(icons_[i], key + i);
    }
    for (std::size_t i = 0; i < problems_.size(); ++i) {
        cv::Mat3b big(cardH * kSuper, cardW * kSuper);
        drawProblem(static_cast<ProblemKind>(i), big, cardW * kSuper,
                    static_cast<double>(cardW) / cardH);
        problems_[i].image = cardToPicture(big, cardW, cardH);
        bind(problems_[i], key + icons_.size() + i);
    }
}

}  // namespace puppet::firmware
