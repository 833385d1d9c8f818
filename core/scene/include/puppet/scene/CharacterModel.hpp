#pragma once

// What every character showing one drawing shares (spine-cpp's SkeletonData): the rig, its
// retargeting figure, texture references, and per mesh variant the triangle orders of the render
// groups (spec 3.10) and a point-location grid for part anchors (spec 3.9). Built once per rig
// (allocates); read-only afterwards, so any number of characters may use it at once.
//
// Ownership: borrows the rig, which must outlive the model (and every character using it).

#include <array>
#include <cstdint>
#include <vector>

#include <glm/vec2.hpp>

#include <puppet/base/Joints.hpp>
#include <puppet/base/Result.hpp>
#include <puppet/retarget/Figure.hpp>
#include <puppet/retarget/Retarget.hpp>
#include <puppet/rig/Rig.hpp>
#include <puppet/scene/DrawList.hpp>

namespace puppet::scene {

// A uniform grid over a rest mesh's bounding box listing the triangles overlapping each cell.
struct TriangleGrid {
    glm::dvec2 origin{0.0};
    double cell = 1;
    int cols = 0, rows = 0;
    std::vector<std::uint32_t> start;      // cols * rows + 1 offsets into `triangles`
    std::vector<std::uint32_t> triangles;  // triangle ids, cell by cell
};

struct VariantOrder {
    // Triangles of each render group in draw order (spec 3.10: inside a bone by descending
    // triBoneDist). Trunk: all trunk bones; limbs: proximal and distal bone, by drawing-side limb.
    std::vector<std::uint32_t> trunk;
    std::array<std::vector<std::uint32_t>, kLimbCount> proximal, distal;
    std::vector<std::uint8_t> triGroup;  // #F: retarget::Group of each triangle
    TriangleGrid grid;
    // Triangles per silhouette segment id (sorted ids; the attach fallback of spec 3.9).
    std::vector<int> segmentIds;
    std::vector<std::vector<std::uint32_t>> segmentTriangles;
    // Enclosure references by a segment (spec 3.9.4): for each enclosingSegment of the view's
    // enclosed parts (sorted ids), the triangles of that segment and of its child segments.
    std::vector<int> enclosureIds;
    std::vector<std::vector<std::uint32_t>> enclosureTriangles;
};

// The retargeting figure of a rig (rest joints and limb chains per view, variant feet, height,
// leg length, ground offset); needs no ARAP data, so tools can use a rig loaded without it.
Result<retarget::Figure> figureFromRig(const rig::Rig& rig);

class CharacterModel {
public:
    // Validates what the frame loop relies on (indices in range, ARAP data matching each mesh,
    // textures present) and precomputes the orders; the error names what is wrong.
    static Result<CharacterModel> create(const rig::Rig& rig);

    const rig::Rig& rig() const { return *rig_; }
    const retarget::Figure& figure() const { return figure_; }
    const VariantOrder& order(Dir view, int variant) const {
        return orders_[view == Dir::Right ? 1 : 0][static_cast<std::size_t>(variant)];
    }
    // One reference per rig texture, keys from newTextureKeys() (stable for the model's life).
    const TextureRef& texture(int index) const {
        return textures_[static_cast<std::size_t>(index)];
    }

    std::size_t maxVertices() const { return maxVertices_; }
    std::size_t maxTriangles() const { return maxTriangles_; }
    std::size_t maxHandles() const { return maxHandles_; }
    std::size_t maxParts() const { return maxParts_; }
    // Layers of a view sorted by hierarchy depth, then annotation id (spec 3.10).
    const std::vector<std::uint32_t>& partOrder(Dir view) const {
        return partOrder_[view == Dir::Right ? 1 : 0];
    }

private:
    CharacterModel() = default;

    const rig::Rig* rig_ = nullptr;
    retarget::Figure figure_;
    std::array<std::vector<VariantOrder>, 2> orders_;
    std::array<std::vector<std::uint32_t>, 2> partOrder_;
    std::vector<TextureRef> textures_;
    std::size_t maxVertices_ = 0, maxTriangles_ = 0, maxHandles_ = 0, maxParts_ = 0;
};

}  // namespace puppet::scene
