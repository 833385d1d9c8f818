// Mapping a skeleton by its shape when the joint names say nothing.
//
// 1. Limb ends: a child subtree is significant when its longest bone path is at least tau
//    (a fraction of the skeleton's longest root-to-leaf path). Scanning tau from large to small,
//    the first hierarchy with exactly five significant ends is taken: head, two hands, two feet
//    (fingers, toes and face joints are short and drop out).
// 2. The three ends whose common ancestor is deepest are head and hands; that ancestor is the
//    torso (top of the spine). The other two are the feet; their common ancestor is the hips.
//    The head is the end nearest the torso along its chain; the neck is that chain's first joint.
// 3. Along each limb chain, joints that never bend in the sampled frames (twist and helper
//    joints) are skipped; the last two bending joints before the hand are shoulder and elbow.
//    In a leg, the ankle is the last joint where the chain turns by 45 degrees or more (the foot
//    is at right angles to the shin); the toe is the joint after it; hip and knee are the last
//    two bending joints before the ankle. A bone-length ratio check falls back to proportions.
// 4. Sides: forward is where the toes point (else where the knees bend); left = up x forward.

#include <algorithm>
#include <cmath>
#include <numbers>
#include <optional>

#include <glm/geometric.hpp>

#include <puppet/motion/Skeleton.hpp>

namespace puppet::motion {

namespace {

constexpr double kDegrees = 180.0 / std::numbers::pi;

struct Tree {
    const Bvh& bvh;
    std::vector<std::vector<int>> children;
    std::vector<double> length;  // bone from the parent, source units
    std::vector<double> reach;   // longest bone path below the node
    std::vector<int> depth;

    explicit Tree(const Bvh& b) : bvh(b) {
        const std::size_t n = b.nodes.size();
        children.resize(n);
        length.assign(n, 0.0);
        reach.assign(n, 0.0);
        depth.assign(n, 0);
        for (std::size_t i = 1; i < n; ++i) {
            const auto p = static_cast<std::size_t>(b.nodes[i].parent);
            children[p].push_back(static_cast<int>(i));
            length[i] = glm::length(b.nodes[i].offset);
            depth[i] = depth[p] + 1;
        }
        for (std::size_t i = n; i-- > 1;) {
            const auto p = static_cast<std::size_t>(b.nodes[i].parent);
            reach[p] = std::max(reach[p], length[i] + reach[i]);
        }
    }

    int parent(int i) const { return bvh.nodes[static_cast<std::size_t>(i)].parent; }
    bool endSite(int i) const { return bvh.nodes[static_cast<std::size_t>(i)].endSite; }

    int lca(int a, int b) const {
        while (depth[static_cast<std::size_t>(a)] > depth[static_cast<std::size_t>(b)]) {
            a = parent(a);
        }
        while (depth[static_cast<std::size_t>(b)] > depth[static_cast<std::size_t>(a)]) {
            b = parent(b);
        }
        while (a != b) {
            a = parent(a);
            b = parent(b);
        }
        return a;
    }
    bool isAncestor(int a, int node) const {
        for (int i = node; i >= 0; i = parent(i)) {
            if (i == a) {
                return true;
            }
        }
        return false;
    }
    // Nodes from `from` down to `to`, both included; `from` must be an ancestor.
    std::vector<int> path(int from, int to) const {
        std::vector<int> out;
        for (int i = to; i != from && i >= 0; i = parent(i)) {
            out.push_back(i);
        }
        out.push_back(from);
        std::reverse(out.begin(), out.end());
        return out;
    }
    // Continues from `node` down its longest branch to a leaf (node excluded).
    std::vector<int> longestBranch(int node) const {
        std::vector<int> out;
        for (;;) {
            const auto& kids = children[static_cast<std::size_t>(node)];
            if (kids.empty()) {
                return out;
            }
            node = *std::max_element(kids.begin(), kids.end(), [&](int a, int b) {
                return length[static_cast<std::size_t>(a)] + reach[static_cast<std::size_t>(a)] <
                       length[static_cast<std::size_t>(b)] + reach[static_cast<std::size_t>(b)];
            });
            out.push_back(node);
        }
    }
    double pathLength(const std::vector<int>& nodes, std::size_t from, std::size_t to) const {
        double sum = 0;
        for (std::size_t k = from + 1; k <= to; ++k) {
            sum += length[static_cast<std::size_t>(nodes[k])];
        }
        return sum;
    }
};

// Limb ends at significance threshold tau: joints with no significant child subtree.
std::vector<int> limbEnds(const Tree& tree, double tau) {
    std::vector<int> ends;
    std::vector<int> stack{0};
    while (!stack.empty()) {
        const int i = stack.back();
        stack.pop_back();
        bool any = false;
        for (int c : tree.children[static_cast<std::size_t>(i)]) {
            if (tree.length[static_cast<std::size_t>(c)] +
                    tree.reach[static_cast<std::size_t>(c)] >=
                tau) {
                stack.push_back(c);
                any = true;
            }
        }
        if (!any) {
            const int joint = tree.endSite(i) ? tree.parent(i) : i;
            if (std::find(ends.begin(), ends.end(), joint) == ends.end()) {
                ends.push_back(joint);
            }
        }
    }
    return ends;
}

// Turning angle of a chain at each of its nodes over the samples (degrees).
struct Bend {
    double max = 0;
    double range = 0;
    double median = 0;
    bool degenerate = true;  // no distinct neighbour on one side
};

std::vector<Bend> bends(const std::vector<int>& chain, const PoseSamples& poses, double eps) {
    std::vector<Bend> out(chain.size());
    std::vector<double> angles;
    for (std::size_t i = 1; i + 1 < chain.size(); ++i) {
        angles.clear();
        for (std::size_t s = 0; s < poses.frames.size(); ++s) {
            const auto p = poses.at(s);
            const glm::dvec3 here = p[static_cast<std::size_t>(chain[i])];
            std::optional<glm::dvec3> before;
            std::optional<glm::dvec3> after;
            for (std::size_t k = i; k-- > 0;) {
                if (glm::length(p[static_cast<std::size_t>(chain[k])] - here) > eps) {
                    before = p[static_cast<std::size_t>(chain[k])];
                    break;
                }
            }
            for (std::size_t k = i + 1; k < chain.size(); ++k) {
                if (glm::length(p[static_cast<std::size_t>(chain[k])] - here) > eps) {
                    after = p[static_cast<std::size_t>(chain[k])];
                    break;
                }
            }
            if (!before || !after) {
                continue;
            }
            const double c =
                glm::dot(glm::normalize(here - *before), glm::normalize(*after - here));
            angles.push_back(std::acos(std::clamp(c, -1.0, 1.0)) * kDegrees);
        }
        if (angles.empty()) {
            continue;
        }
        Bend& b = out[i];
        b.degenerate = false;
        const auto [lo, hi] = std::minmax_element(angles.begin(), angles.end());
        b.max = *hi;
        b.range = *hi - *lo;
        std::nth_element(angles.begin(),
                         angles.begin() + static_cast<std::ptrdiff_t>(angles.size() / 2),
                         angles.end());
        b.median = angles[angles.size() / 2];
    }
    return out;
}

// In chain [base, ..., end], the two joints before `end` that hold the upper and the lower
// bone of the limb (shoulder and elbow, hip and knee). `ratio` is the lower bone's typical
// share of the two.
std::optional<std::pair<int, int>> upperAndMiddle(const Tree& tree, const std::vector<int>& chain,
                                                  const PoseSamples& poses, double ratio,
                                                  double eps) {
    const std::size_t end = chain.size() - 1;
    if (end < 2) {
        return std::nullopt;
    }
    const auto bend = bends(chain, poses, eps);
    auto share = [&](std::size_t upper, std::size_t middle) {
        const double whole = tree.pathLength(chain, upper, end);
        return whole > 0 ? tree.pathLength(chain, middle, end) / whole : 0.0;
    };
    // Twist and helper joints never bend, so the last two joints that do are the limb's
    // (checked against the usual bone proportions).
    std::vector<std::size_t> bending;
    for (std::size_t i = 1; i < end; ++i) {
        if (!bend[i].degenerate && (bend[i].max >= 10.0 || bend[i].range >= 5.0)) {
            bending.push_back(i);
        }
    }
    if (bending.size() >= 2) {
        const std::size_t u = bending[bending.size() - 2];
        const std::size_t m = bending.back();
        const double r = share(u, m);
        if (r >= ratio - 0.17 && r <= ratio + 0.2) {
            return std::pair{chain[u], chain[m]};
        }
    }
    // A straight limb: from the last joint that bends, the middle joint sits where the usual
    // proportions put it.
    std::size_t u = 1;
    for (std::size_t i : bending) {
        if (i + 1 < end) {
            u = i;
        }
    }
    while (u + 2 < end && bend[u].degenerate) {
        ++u;
    }
    if (u + 1 >= end) {
        return std::nullopt;
    }
    std::size_t m = u + 1;
    for (std::size_t k = u + 1; k < end; ++k) {
        if (!bend[k].degenerate && std::abs(share(u, k) - ratio) < std::abs(share(u, m) - ratio)) {
            m = k;
        }
    }
    return std::pair{chain[u], chain[m]};
}

glm::dvec3 across(const glm::dvec3& v, const glm::dvec3& up) {
    return v - glm::dot(v, up) * up;
}

}  // namespace

Result<SkeletonMap> mapByTopology(const Bvh& bvh, const PoseSamples& poses) {
    if (bvh.nodes.empty() || poses.frames.empty() || poses.nodeCount != bvh.nodes.size()) {
        return fail(Errc::InvalidArgument, "no skeleton or no sampled poses");
    }
    const Tree tree(bvh);
    const double longest = tree.reach[0];
    if (!(longest > 0)) {
        return fail(Errc::NotFound, "the skeleton has no extent (every OFFSET is zero)");
    }
    const double eps = 1e-6 * longest;

    std::vector<int> ends;
    int torso = -1;
    std::array<int, 3> upper{};
    std::array<int, 2> feet{};
    std::vector<std::size_t> seen;
    for (double fraction : {0.30, 0.26, 0.22, 0.19, 0.16, 0.14, 0.12, 0.10, 0.085, 0.07, 0.06}) {
        ends = limbEnds(tree, fraction * longest);
        seen.push_back(ends.size());
        if (ends.size() != 5) {
            continue;
        }
        // An End Site stands for its joint, so a joint with an End Site and joint children (a
        // chest carrying the head as an End Site beside the arms) can be an "end" above other
        // ends: no limb ends there.
        bool nested = false;
        for (std::size_t i = 0; i < ends.size(); ++i) {
            for (std::size_t j = 0; j < ends.size(); ++j) {
                nested = nested || (i != j && tree.isAncestor(ends[i], ends[j]));
            }
        }
        if (nested) {
            continue;
        }
        int all = ends[0];
        for (int e : ends) {
            all = tree.lca(all, e);
        }
        int bestDepth = -1;
        int ties = 0;
        for (int a = 0; a < 5; ++a) {
            for (int b = a + 1; b < 5; ++b) {
                for (int c = b + 1; c < 5; ++c) {
                    const auto ua = static_cast<std::size_t>(a);
                    const auto ub = static_cast<std::size_t>(b);
                    const auto uc = static_cast<std::size_t>(c);
                    const int l = tree.lca(tree.lca(ends[ua], ends[ub]), ends[uc]);
                    const int d = tree.depth[static_cast<std::size_t>(l)];
                    if (d <= tree.depth[static_cast<std::size_t>(all)]) {
                        continue;
                    }
                    if (d > bestDepth) {
                        bestDepth = d;
                        ties = 0;
                        torso = l;
                        upper = {ends[ua], ends[ub], ends[uc]};
                    } else if (d == bestDepth) {
                        ++ties;
                    }
                }
            }
        }
        if (bestDepth < 0 || ties > 0) {
            torso = -1;
            continue;
        }
        std::size_t k = 0;
        for (int e : ends) {
            if (std::find(upper.begin(), upper.end(), e) == upper.end()) {
                feet[k++] = e;
            }
        }
        if (tree.isAncestor(torso, feet[0]) || tree.isAncestor(torso, feet[1])) {
            torso = -1;
            continue;
        }
        break;
    }
    if (torso < 0) {
        const auto [few, many] = std::minmax_element(seen.begin(), seen.end());
        const std::string count =
            *few == *many ? std::to_string(*few)
                          : "from " + std::to_string(*few) + " to " + std::to_string(*many);
        return fail(Errc::NotFound,
                    "no head, two arms and two legs found: the hierarchy has " + count +
                        " limb ends, never a head and two hands on one spine plus two feet");
    }
    const int hips = tree.lca(feet[0], feet[1]);

    // Head: the upper end nearest the torso.
    std::array<std::vector<int>, 3> upperChains;
    std::size_t head = 0;
    for (std::size_t k = 0; k < 3; ++k) {
        upperChains[k] = tree.path(torso, upper[k]);
        if (tree.pathLength(upperChains[k], 0, upperChains[k].size() - 1) <
            tree.pathLength(upperChains[head], 0, upperChains[head].size() - 1)) {
            head = k;
        }
    }
    if (upperChains[head].size() < 2) {
        return fail(Errc::NotFound, "the head's chain has no joint below the torso");
    }
    const int neck = upperChains[head][1];

    SkeletonMap map;
    map.convention = "topology";
    map.nodes.fill(-1);
    map.nodes[static_cast<std::size_t>(index(Joint::Root))] = hips;
    map.nodes[static_cast<std::size_t>(index(Joint::Hip))] = hips;
    map.nodes[static_cast<std::size_t>(index(Joint::Torso))] = torso;
    map.nodes[static_cast<std::size_t>(index(Joint::Neck))] = neck;

    struct Limb {
        int upper = -1, middle = -1, end = -1, toe = -1;
    };
    std::array<Limb, 2> arms;
    std::array<Limb, 2> legs;
    std::size_t arm = 0;
    for (std::size_t k = 0; k < 3; ++k) {
        if (k == head) {
            continue;
        }
        // The hand: down from the limb end to the first joint that branches (the fingers) or
        // to the last joint of an unbranched chain.
        int hand = upper[k];
        for (;;) {
            const auto& kids = tree.children[static_cast<std::size_t>(hand)];
            if (kids.size() != 1 || tree.endSite(kids[0])) {
                break;
            }
            hand = kids[0];
        }
        upperChains[k] = tree.path(torso, hand);
        const auto um = upperAndMiddle(tree, upperChains[k], poses, 0.46, eps);
        if (!um) {
            return fail(Errc::NotFound, "the arm ending at " +
                                            bvh.nodes[static_cast<std::size_t>(upper[k])].name +
                                            " has too few joints for shoulder, elbow and hand");
        }
        arms[arm++] = {um->first, um->second, hand, -1};
    }
    for (std::size_t k = 0; k < 2; ++k) {
        std::vector<int> chain = tree.path(hips, feet[k]);
        const auto rest = tree.longestBranch(feet[k]);
        chain.insert(chain.end(), rest.begin(), rest.end());
        const auto bend = bends(chain, poses, eps);
        // The ankle: the first sharp turn (the foot bone) beyond the thigh and the shin.
        const double whole = tree.pathLength(chain, 0, chain.size() - 1);
        std::size_t ankle = 0;
        for (std::size_t i = 1; i + 1 < chain.size() && ankle == 0; ++i) {
            if (!bend[i].degenerate && bend[i].median >= 45.0 && !tree.endSite(chain[i]) &&
                tree.pathLength(chain, 0, i) >= 0.55 * whole) {
                ankle = i;
            }
        }
        if (ankle == 0) {  // no foot bone: the chain's last joint
            ankle = chain.size() - 1;
            while (ankle > 0 && tree.endSite(chain[ankle])) {
                --ankle;
            }
        }
        std::vector<int> leg = chain;
        leg.resize(ankle + 1);
        const auto um = upperAndMiddle(tree, leg, poses, 0.5, eps);
        if (!um) {
            return fail(Errc::NotFound, "the leg ending at " +
                                            bvh.nodes[static_cast<std::size_t>(chain[ankle])].name +
                                            " has too few joints for hip, knee and ankle");
        }
        int toe = -1;
        if (ankle + 1 < chain.size() && !tree.endSite(chain[ankle + 1])) {
            toe = chain[ankle + 1];
        }
        legs[k] = {um->first, um->second, chain[ankle], toe};
    }

    // Forward per sample, from the toes or the knees; left = up x forward.
    int armVote = 0;
    int legVote = 0;
    for (std::size_t s = 0; s < poses.frames.size(); ++s) {
        const auto p = poses.at(s);
        auto at = [&](int node) {
            return p[static_cast<std::size_t>(node)];
        };
        const glm::dvec3 rise = at(torso) - at(hips);
        if (glm::length(rise) <= eps) {
            continue;
        }
        const glm::dvec3 up = glm::normalize(rise);
        glm::dvec3 forward(0.0);
        if (legs[0].toe >= 0 && legs[1].toe >= 0) {
            for (const Limb& l : legs) {
                const glm::dvec3 f = across(at(l.toe) - at(l.end), up);
                if (glm::length(f) > eps) {
                    forward += glm::normalize(f);
                }
            }
        } else {
            for (const Limb& l : legs) {
                const glm::dvec3 f = across(at(l.middle) - 0.5 * (at(l.upper) + at(l.end)), up);
                const double legLength = glm::length(at(l.middle) - at(l.upper));
                if (glm::length(f) > 0.03 * legLength) {
                    forward += glm::normalize(f);
                }
            }
        }
        if (glm::length(forward) <= 1e-6) {
            continue;
        }
        const glm::dvec3 left = glm::cross(up, glm::normalize(forward));
        const double legSide = glm::dot(at(legs[0].upper) - at(legs[1].upper), left);
        const double armSide = glm::dot(at(arms[0].upper) - at(arms[1].upper), left);
        legVote += legSide > 0 ? 1 : legSide < 0 ? -1 : 0;
        armVote += armSide > 0 ? 1 : armSide < 0 ? -1 : 0;
    }
    if (legVote == 0 || armVote == 0) {
        return fail(Errc::NotFound,
                    "cannot tell left from right: the skeleton has no toes and its "
                    "knees never bend in the clip");
    }
    const Limb& leftLeg = legVote > 0 ? legs[0] : legs[1];
    const Limb& rightLeg = legVote > 0 ? legs[1] : legs[0];
    const Limb& leftArm = armVote > 0 ? arms[0] : arms[1];
    const Limb& rightArm = armVote > 0 ? arms[1] : arms[0];
    auto set = [&](Joint j, int node) {
        map.nodes[static_cast<std::size_t>(index(j))] = node;
    };
    set(Joint::LeftShoulder, leftArm.upper);
    set(Joint::LeftElbow, leftArm.middle);
    set(Joint::LeftHand, leftArm.end);
    set(Joint::RightShoulder, rightArm.upper);
    set(Joint::RightElbow, rightArm.middle);
    set(Joint::RightHand, rightArm.end);
    set(Joint::LeftHip, leftLeg.upper);
    set(Joint::LeftKnee, leftLeg.middle);
    set(Joint::LeftFoot, leftLeg.end);
    set(Joint::RightHip, rightLeg.upper);
    set(Joint::RightKnee, rightLeg.middle);
    set(Joint::RightFoot, rightLeg.end);
    map.nodes[kLeftToe] = leftLeg.toe;
    map.nodes[kRightToe] = rightLeg.toe;
    if (auto s = validate(bvh, map); !s) {
        return fail(Errc::NotFound, "the shape gives no consistent mapping: " + s.error().message);
    }
    return map;
}

}  // namespace puppet::motion
