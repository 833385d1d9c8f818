// Drawing understanding speed (issue 4: a 12-megapixel photo to a complete annotation in under
// 400 ms). The photo is char4's original (4032 x 3024 JPEG, EXIF-rotated) when the shared data
// is there, else a synthetic page photographed on a table at the same size. Run with
//   understanding_bench --benchmark_repetitions=9 --benchmark_report_aggregates_only=true
// and read the medians; the *_ms counters of BM_Understand are its stages.

#include <filesystem>
#include <optional>

#include <benchmark/benchmark.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <puppet/annotation/Cues.hpp>
#include <puppet/annotation/Skeleton.hpp>
#include <puppet/annotation/Understand.hpp>
#include <puppet/image/Figure.hpp>
#include <puppet/image/Lighting.hpp>
#include <puppet/image/Page.hpp>
#include <puppet/image/Read.hpp>

#include "Synthetic.hpp"

namespace {

using namespace puppet;

std::optional<std::filesystem::path> photoPath() {
    const char* env = std::getenv("PUPPET_DATA_DIR");
    const std::filesystem::path dir = env ? env : PUPPET_DEFAULT_DATA_DIR;
    const auto p = dir / "animated-drawings/characters/char4/original_img.png";
    if (std::filesystem::exists(p)) {
        return p;
    }
    return std::nullopt;
}

const cv::Mat3b& photo() {
    static const cv::Mat3b img = [] {
        if (const auto p = photoPath()) {
            if (auto r = image::readImage(*p)) {
                return *r;
            }
        }
        cv::Mat3b page = testing::blankPage({2480, 3508});
        testing::FigureSpec f;
        f.top = {1240, 700};
        f.height = 2200;
        f.stroke = 10;
        testing::drawFigure(page, f);
        testing::PhotoSpec s;
        s.size = {3024, 4032};
        s.corners = {cv::Point2f(400, 300), cv::Point2f(2650, 380), cv::Point2f(2800, 3700),
                     cv::Point2f(250, 3600)};
        return testing::renderPhoto(page, s);
    }();
    return img;
}

void BM_Understand(benchmark::State& state) {
    const cv::Mat3b& img = photo();
    // Warm-up: OpenCV initializes lazily (thread pool, tables) on the first calls.
    benchmark::DoNotOptimize(annotation::understand(img));
    annotation::StageTimes sum;
    int n = 0;
    for (auto _ : state) {
        auto u = annotation::understand(img);
        if (!u) {
            state.SkipWithError(u.error().message.c_str());
            return;
        }
        benchmark::DoNotOptimize(u->annotation.joints);
        const auto& m = u->ms;
        sum.page += m.page;
        sum.rectify += m.rectify;
        sum.lighting += m.lighting;
        sum.figure += m.figure;
        sum.drawing += m.drawing;
        sum.skeleton += m.skeleton;
        sum.cues += m.cues;
        ++n;
    }
    state.counters["megapixels"] = static_cast<double>(img.total()) / 1e6;
    state.counters["page_ms"] = sum.page / n;
    state.counters["rectify_ms"] = sum.rectify / n;
    state.counters["lighting_ms"] = sum.lighting / n;
    state.counters["figure_ms"] = sum.figure / n;
    state.counters["drawing_ms"] = sum.drawing / n;
    state.counters["skeleton_ms"] = sum.skeleton / n;
    state.counters["cues_ms"] = sum.cues / n;
}
BENCHMARK(BM_Understand)->Unit(benchmark::kMillisecond)->UseRealTime();

// The stages one by one, each on the previous stage's output.
struct Stages {
    image::Page page;
    cv::Mat3b work, norm;
    cv::Mat1b paper;
    annotation::Annotation annotation;
};

const Stages& stages() {
    static const Stages s = [] {
        Stages st;
        st.page = *image::findPage(photo());
        const double scale =
            std::min(1.0, 1000.0 / std::max(st.page.size.width, st.page.size.height));
        st.work = image::rectify(photo(), st.page, scale);
        cv::resize(st.page.paper, st.paper, st.work.size(), 0, 0, cv::INTER_NEAREST);
        st.norm = image::normalizeLighting(st.work, st.paper);
        st.annotation = annotation::understand(photo())->annotation;
        return st;
    }();
    return s;
}

void BM_Page(benchmark::State& state) {
    for (auto _ : state) {
        benchmark::DoNotOptimize(image::findPage(photo()));
    }
}
BENCHMARK(BM_Page)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_PageWithoutTemplateSearch(benchmark::State& state) {
    image::PageOptions o;
    o.useTemplate = false;
    for (auto _ : state) {
        benchmark::DoNotOptimize(image::findPage(photo(), o));
    }
}
BENCHMARK(BM_PageWithoutTemplateSearch)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_Rectify(benchmark::State& state) {
    const auto& s = stages();
    const double scale = std::min(1.0, 1000.0 / std::max(s.page.size.width, s.page.size.height));
    for (auto _ : state) {
        benchmark::DoNotOptimize(image::rectify(photo(), s.page, scale));
    }
}
BENCHMARK(BM_Rectify)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_Lighting(benchmark::State& state) {
    const auto& s = stages();
    for (auto _ : state) {
        benchmark::DoNotOptimize(image::normalizeLighting(s.work, s.paper));
    }
}
BENCHMARK(BM_Lighting)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_Figure(benchmark::State& state) {
    const auto& s = stages();
    for (auto _ : state) {
        benchmark::DoNotOptimize(image::segmentFigure(s.work, s.paper));
    }
}
BENCHMARK(BM_Figure)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_Skeleton(benchmark::State& state) {
    const auto& s = stages();
    for (auto _ : state) {
        benchmark::DoNotOptimize(annotation::fitSkeleton(s.annotation.mask));
    }
}
BENCHMARK(BM_Skeleton)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_Cues(benchmark::State& state) {
    const auto& s = stages();
    for (auto _ : state) {
        annotation::Annotation a = s.annotation;
        benchmark::DoNotOptimize(annotation::findCues(a));
    }
}
BENCHMARK(BM_Cues)->Unit(benchmark::kMillisecond)->UseRealTime();

// File decoding (the CLI's cost, not the kiosk's: the camera delivers raw frames).
void BM_DecodeJpeg(benchmark::State& state) {
    const auto p = photoPath();
    if (!p) {
        state.SkipWithError("no photo file (shared data absent)");
        return;
    }
    for (auto _ : state) {
        benchmark::DoNotOptimize(image::readImage(*p));
    }
}
BENCHMARK(BM_DecodeJpeg)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
