#pragma once

// Every picture of the kiosk's interface, drawn by our own code at start-up (no image files, no
// words: the children it is made for cannot read). Icons are white shapes with a soft alpha
// edge that the screen tints (the colours of the board's buttons); problem pictures are small
// scenes on a rounded card (a page in the dark with a lamp, a camera with its plug pulled, ...).
// Pixels are BGRA, straight alpha, sRGB, ready for scene::TextureRef; they live as long as the
// book.

#include <array>
#include <cstdint>
#include <string_view>
#include <vector>

#include <opencv2/core.hpp>

#include <puppet/base/Result.hpp>
#include <puppet/scene/DrawList.hpp>

namespace puppet::firmware {

enum class Icon : std::uint8_t {
    White,  // a plain square (lines, panels, flashes)
    Disc,   // a filled circle
    Ring,   // a circle outline
    Play,   // the big button's triangle
    Next,   // the next-motion button: two triangles
    Turn,   // the turn button: a circular arrow
    Camera,
    Sheet,  // a sheet of paper with a little figure on it
    Hand,   // a pointing hand (press here)
    Check,  // a tick
    Cross,
    Scissors,    // split a segment
    Foot,        // flip a foot
    Eye,         // part regions
    ArrowLeft,   // facing left
    ArrowRight,  // facing right
    Undo,
    Trash,      // clear the gallery
    Crosshair,  // calibrate the touchscreen
    Frame,      // frame the camera
    Lines,      // logs
    Back,       // leave
    Film,       // clip set
    Star,
    Gear,
    Figure,  // a little person (the gallery, the demo)
    Count
};

enum class ProblemKind : std::uint8_t {
    NoFigure,  // nothing that looks like a figure on the page
    TooDark,
    Blurred,
    TwoFigures,
    NoPage,      // no sheet under the camera
    CutOff,      // the sheet runs out of the picture
    CameraGone,  // the camera is unplugged or broken
    DiskFull,    // the gallery cannot save
    NotBiped,    // a figure, but not one with two arms and two legs
    Internal,    // anything else: a friendly face and a way back
    Count
};
std::string_view name(ProblemKind kind);
std::string_view name(Icon icon);  // snake_case, for file names and logs

// The picture for a drawing or photo that could not be used: by the error's refusal, else by its
// code (never by the words of its message).
ProblemKind problemFor(const Error& e);

class PictureBook {
public:
    // iconPx: icon texture size (square); cardW x cardH: problem pictures.
    explicit PictureBook(int iconPx = 128, int cardW = 480, int cardH = 320);
    PictureBook(const PictureBook&) = delete;
    PictureBook& operator=(const PictureBook&) = delete;

    const scene::TextureRef& icon(Icon i) const { return icons_[static_cast<std::size_t>(i)].ref; }
    const scene::TextureRef& problem(ProblemKind p) const {
        return problems_[static_cast<std::size_t>(p)].ref;
    }
    // The same pixels as a cv::Mat (BGRA), for tests and for writing them out.
    cv::Mat4b iconImage(Icon i) const { return icons_[static_cast<std::size_t>(i)].image; }
    cv::Mat4b problemImage(ProblemKind p) const {
        return problems_[static_cast<std::size_t>(p)].image;
    }

private:
    struct Picture {
        cv::Mat4b image;
        scene::TextureRef ref;
    };
    static void bind(Picture& p, std::uint64_t key);

    std::array<Picture, static_cast<std::size_t>(Icon::Count)> icons_;
    std::array<Picture, static_cast<std::size_t>(ProblemKind::Count)> problems_;
};

}  // namespace puppet::firmware
