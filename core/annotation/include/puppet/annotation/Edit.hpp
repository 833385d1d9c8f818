#pragma once

// Corrections on the touchscreen (issue 4): each edit checks its input, leaves a valid document
// (validate()) or changes nothing and says why, and can be undone and redone.
//
// The history keeps whole document states; masks are shared between states (cv::Mat reference
// counting) and an edit never writes into a mask it did not allocate, so a state costs little
// more than the masks the edit created.

#include <string>
#include <vector>

#include <glm/vec2.hpp>
#include <opencv2/core.hpp>

#include <puppet/annotation/Annotation.hpp>
#include <puppet/base/Result.hpp>

namespace puppet::annotation {

enum class Side : std::uint8_t { Left, Right };  // the figure's own left/right (the chains)

class EditHistory {
public:
    // `initial` should be valid (validate()); an invalid one makes every edit fail with the
    // validation's message until the problem is fixed by an edit that is itself valid.
    explicit EditHistory(Annotation initial, std::size_t maxSteps = 64);

    const Annotation& current() const { return states_[index_]; }
    bool canUndo() const { return index_ > 0; }
    bool canRedo() const { return index_ + 1 < states_.size(); }
    Status undo();
    Status redo();
    // What the last edit did ("move left_hand", ...), for the undo button's label.
    const std::string& lastEdit() const { return labels_[index_]; }

    // A joint to drawing px `to` (inside the figure, within jointTolerancePx()).
    Status moveJoint(Joint joint, glm::dvec2 to);
    // A foot's direction Left <-> Right (a foot facing None has no direction to flip).
    Status flipFoot(Side foot);
    Status setFoot(Side foot, bool present, Dir dir);

    // Part attributes.
    Status setPartTranslate(int partId, Translate t);
    Status setPartDir(int partId, Dir d);
    Status togglePartEnclosed(int partId);
    Status togglePartHideOnBack(int partId);
    // The mark under drawing px `at` becomes a part region (of the deepest segment holding it,
    // or of the figure), with the attributes of a face feature (smooth, enclosed, hidden on the
    // back). Returns the new part's id.
    Result<int> makePartFromMark(cv::Point at, const std::string& label);
    // A part region is no longer one; its children move to its parent, and a group left with
    // no child goes too.
    Status removePart(int partId);

    // Splits segment `segmentId` (-1: the whole figure, when it has no segments yet) at drawing
    // row `y`: the pixels above keep the id (or get a new one), those at and below get a new
    // segment; parts follow the half holding most of their pixels. Returns the lower one's id.
    Result<int> splitSegment(int segmentId, int y, Dir upper, Dir lower);
    Status setSegmentDir(int segmentId, Dir d);

private:
    Status commit(Annotation next, std::string label);

    std::vector<Annotation> states_;
    std::vector<std::string> labels_;
    std::size_t index_ = 0;
    std::size_t maxSteps_;
};

}  // namespace puppet::annotation
