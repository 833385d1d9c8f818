#pragma once

// The annotation document on disk (format and schema: core/annotation/FORMAT.md):
// DIR/annotations.json plus PNG files it names (texture, figure mask, one per segment and part).
// Loading validates everything and says exactly what is wrong; saving refuses an invalid document.

#include <cstdint>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <string_view>

#include <opencv2/core.hpp>

#include <puppet/annotation/Annotation.hpp>
#include <puppet/base/Result.hpp>

namespace puppet::annotation {

inline constexpr std::string_view kDocumentFile = "annotations.json";
inline constexpr std::string_view kFormatName = "puppet-annotation";

// Safety limits of the loader (bad or hostile files are refused, never trusted).
inline constexpr std::size_t kMaxJsonBytes = 4u << 20;
inline constexpr std::size_t kMaxImageFileBytes = 128u << 20;
inline constexpr int kMaxImageSide = 8192;
// All of a document's images together (texture, masks), decoded: a few KB of blank PNGs once
// declared 320 masks of 4096 x 4096 and took 5.5 GB before the first check refused them.
inline constexpr std::uint64_t kMaxDocumentPixels = std::uint64_t{1} << 29;
inline constexpr int kMaxSegments = 64;
inline constexpr int kMaxSegmentId = 32767;  // the rig keeps a triangle's segment in 16 bits
inline constexpr int kMaxParts = 256;
inline constexpr std::size_t kMaxLabelLength = 64;
// The shortest drawn bone the pose can drive (px): a joint closer to its parent is refused.
inline constexpr double kMinBonePx = 1.0;

// The distal joint of the first driven bone shorter than kMinBonePx, if any.
std::optional<Joint> shortBone(const Annotation& a);

// How far a joint may lie outside the figure mask (drawing px): max(4 px, 3% of the mask's
// height). Thin limbs drawn with one pencil line put joints on the line's edge.
double jointTolerancePx(const cv::Mat1b& figureMask);

// Empty when `t` is a keyview transform a part may have: finite, a 2D affine transform (bottom
// row 0 0 1), invertible, shifting at most `maxShift` px (4 drawing sizes) and scaling at most
// 64 times; else what is wrong with it ("scales the part more than 64 times").
std::string keyviewProblem(const glm::dmat3& t, double maxShift);

// Checks every invariant of spec section 1 (masks binary, image-sized and inside the figure mask,
// one connected figure, joints inside the mask within jointTolerancePx, segments partitioning
// their parent, an acyclic hierarchy, mask-less parts with children, unique ids, finite numbers).
// The message names the first offending item, e.g. "parts[2] (id 7): mask has 12 pixels outside
// the figure mask, first at (40, 18)".
Status validate(const Annotation& a);

// Reads one image named in annotations.json, as stored (cv::IMREAD_UNCHANGED). `file` has
// already been checked to be a plain file name (no folder part).
using ImageReader = std::function<Result<cv::Mat>(const std::string& file)>;

// Parses annotations.json text and the images it names, then validates. Never throws.
Result<Annotation> parseDocument(std::string_view json, const ImageReader& read);

// load(dir): DIR/annotations.json and its PNG files.
Result<Annotation> load(const std::filesystem::path& dir);

// File names used when saving. Segment and part masks are "segment_<id>.png", "part_<id>.png".
struct SaveOptions {
    std::string textureFile = "texture.png";
    std::string maskFile = "mask.png";
};

// The annotations.json text for `a` (no validation, no images written).
std::string toJson(const Annotation& a, const SaveOptions& options = {});

// Validates, creates DIR if needed, writes the PNG files, then annotations.json (through a
// temporary file and a rename, so a reader never sees a half-written document).
Status save(const Annotation& a, const std::filesystem::path& dir, const SaveOptions& options = {});

// Names used in the JSON for the enums (FORMAT.md).
std::string_view name(Translate t);
std::string_view name(ParentKind k);

}  // namespace puppet::annotation
