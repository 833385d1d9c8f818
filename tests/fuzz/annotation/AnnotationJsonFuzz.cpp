// libFuzzer target: the annotation document's loader (annotations.json) must never crash, hang or
// leak on any input, and anything it accepts must validate. The images a document names are
// served from memory: a small figure mask and texture, whatever the file name.

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

#include <opencv2/imgproc.hpp>

#include <puppet/annotation/Document.hpp>

namespace {

const puppet::annotation::ImageReader& reader() {
    static const cv::Mat1b mask = [] {
        cv::Mat1b m(48, 32, std::uint8_t{0});
        cv::rectangle(m, cv::Rect(8, 4, 16, 40), 255, cv::FILLED);
        return m;
    }();
    static const cv::Mat4b texture(48, 32, cv::Vec4b(200, 200, 200, 255));
    static const puppet::annotation::ImageReader r =
        [](const std::string& file) -> puppet::Result<cv::Mat> {
        if (file.empty() || file[0] == 'x') {
            return puppet::fail(puppet::Errc::NotFound, "no such file");
        }
        if (file.rfind("texture", 0) == 0) {
            return cv::Mat(texture);
        }
        return cv::Mat(mask);
    };
    return r;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    const std::string_view text(reinterpret_cast<const char*>(data), size);
    const auto doc = puppet::annotation::parseDocument(text, reader());
    if (doc && !puppet::annotation::validate(*doc)) {
        __builtin_trap();  // accepted but invalid: a loader bug
    }
    return 0;
}
