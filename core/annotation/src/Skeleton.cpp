#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <queue>

#include <opencv2/imgproc.hpp>

#include <puppet/annotation/Skeleton.hpp>
#include <puppet/image/MaskOps.hpp>

namespace puppet::annotation {

cv::Mat1b thin(const cv::Mat1b& mask) {
    // Zhang & Suen (1984), two sub-iterations until stable, on a copy with a zero border.
    cv::Mat1b img(mask.rows + 2, mask.cols + 2, std::uint8_t{0});
    for (int y = 0; y < mask.rows; ++y) {
        for (int x = 0; x < mask.cols; ++x) {
            img(y + 1, x + 1) = mask(y, x) ? 1 : 0;
        }
    }
    std::vector<cv::Point> del;
    bool changed = true;
    while (changed) {
        changed = false;
        for (int pass = 0; pass < 2; ++pass) {
            del.clear();
            for (int y = 1; y < img.rows - 1; ++y) {
                const auto* up = img.ptr<std::uint8_t>(y - 1);
                const auto* row = img.ptr<std::uint8_t>(y);
                const auto* dn = img.ptr<std::uint8_t>(y + 1);
                for (int x = 1; x < img.cols - 1; ++x) {
                    if (!row[x]) {
                        continue;
                    }
                    // p2..p9 clockwise from north.
                    const int p2 = up[x], p3 = up[x + 1], p4 = row[x + 1], p5 = dn[x + 1];
                    const int p6 = dn[x], p7 = dn[x - 1], p8 = row[x - 1], p9 = up[x - 1];
                    const int b = p2 + p3 + p4 + p5 + p6 + p7 + p8 + p9;
                    if (b < 2 || b > 6) {
                        continue;
                    }
                    const int a = (!p2 && p3) + (!p3 && p4) + (!p4 && p5) + (!p5 && p6) +
                                  (!p6 && p7) + (!p7 && p8) + (!p8 && p9) + (!p9 && p2);
                    if (a != 1) {
                        continue;
                    }
                    if (pass == 0 ? (p2 * p4 * p6 == 0 && p4 * p6 * p8 == 0)
                                  : (p2 * p4 * p8 == 0 && p2 * p6 * p8 == 0)) {
                        del.emplace_back(x, y);
                    }
                }
            }
            for (const auto& p : del) {
                img(p) = 0;
            }
            changed = changed || !del.empty();
        }
    }
    cv::Mat1b out(mask.size());
    for (int y = 0; y < mask.rows; ++y) {
        for (int x = 0; x < mask.cols; ++x) {
            out(y, x) = img(y + 1, x + 1) ? 255 : 0;
        }
    }
    return out;
}

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// The medial axis as a graph: nodes are ends and junctions, edges the pixel chains between them.
// All coordinates in work px.
struct Graph {
    struct Node {
        cv::Point2d p;
        double r = 0.0;  // inscribed radius (distance transform) at the node
        bool alive = true;
    };
    struct Edge {
        int a = -1, b = -1;
        std::vector<cv::Point> px;  // from node a to node b
        double len = 0.0;
        bool alive = true;
    };
    std::vector<Node> nodes;
    std::vector<Edge> edges;

    std::vector<int> edgesOf(int n) const {
        std::vector<int> out;
        for (int e = 0; e < static_cast<int>(edges.size()); ++e) {
            const auto& ed = edges[static_cast<std::size_t>(e)];
            if (ed.alive && (ed.a == n || ed.b == n)) {
                out.push_back(e);
            }
        }
        return out;
    }
    int degree(int n) const { return static_cast<int>(edgesOf(n).size()); }
    int other(int e, int n) const {
        const auto& ed = edges[static_cast<std::size_t>(e)];
        return ed.a == n ? ed.b : ed.a;
    }
};

double chainLength(const std::vector<cv::Point>& px) {
    double len = 0.0;
    for (std::size_t i = 1; i < px.size(); ++i) {
        len += std::hypot(px[i].x - px[i - 1].x, px[i].y - px[i - 1].y);
    }
    return len;
}

const int kDx[8] = {0, 1, 1, 1, 0, -1, -1, -1};
const int kDy[8] = {-1, -1, 0, 1, 1, 1, 0, -1};

Graph buildGraph(const cv::Mat1b& skel, const cv::Mat1f& dt) {
    Graph g;
    const int w = skel.cols, h = skel.rows;
    auto on = [&](int x, int y) {
        return x >= 0 && y >= 0 && x < w && y < h && skel(y, x) != 0;
    };
    cv::Mat1i nodeId(skel.size(), -1);
    cv::Mat1b degree(skel.size(), std::uint8_t{0});
    for (int y = 0; y < h; ++y) {
        for (int x = 0; x < w; ++x) {
            if (!on(x, y)) {
                continue;
            }
            int n = 0;
            for (int k = 0; k < 8; ++k) {
                n += on(x + kDx[k], y + kDy[k]) ? 1 : 0;
            }
            degree(y, x) = static_cast<std::uint8_t>(n);
        }
    }
    // Junction pixels (3+ neighbours) clustered 8-connectedly; ends and isolated pixels alone.
    std::vector<std::vector<cv::Point>> members;
    for (int y = 0; y < h; ++y) {
        for (int x = 0; x < w; ++x) {
            if (!on(x, y) || nodeId(y, x) >= 0 || degree(y, x) == 2) {
                continue;
            }
            const int id = static_cast<int>(g.nodes.size());
            std::vector<cv::Point> cluster{{x, y}};
            nodeId(y, x) = id;
            if (degree(y, x) >= 3) {
                for (std::size_t i = 0; i < cluster.size(); ++i) {
                    const cv::Point c = cluster[i];
                    for (int k = 0; k < 8; ++k) {
                        const int nx = c.x + kDx[k], ny = c.y + kDy[k];
                        if (on(nx, ny) && nodeId(ny, nx) < 0 && degree(ny, nx) >= 3) {
                            nodeId(ny, nx) = id;
                            cluster.emplace_back(nx, ny);
                        }
                    }
                }
            }
            Graph::Node node;
            cv::Point2d sum(0, 0);
            for (const auto& c : cluster) {
                sum += cv::Point2d(c);
                node.r = std::max(node.r, static_cast<double>(dt(c)));
            }
            node.p = sum / static_cast<double>(cluster.size());
            g.nodes.push_back(node);
            members.push_back(std::move(cluster));
        }
    }
    cv::Mat1b visited(skel.size(), std::uint8_t{0});
    for (int n = 0; n < static_cast<int>(g.nodes.size()); ++n) {
        for (const auto& q : members[static_cast<std::size_t>(n)]) {
            for (int k = 0; k < 8; ++k) {
                const cv::Point t(q.x + kDx[k], q.y + kDy[k]);
                if (!on(t.x, t.y) || nodeId(t) == n) {
                    continue;
                }
                if (nodeId(t) >= 0) {
                    if (nodeId(t) > n) {
                        g.edges.push_back({n, nodeId(t), {q, t}, std::hypot(t.x - q.x, t.y - q.y)});
                    }
                    continue;
                }
                if (visited(t)) {
                    continue;
                }
                std::vector<cv::Point> path{q, t};
                visited(t) = 1;
                cv::Point prev = q, cur = t;
                int end = -1;
                for (;;) {
                    cv::Point next(-1, -1);
                    for (int j = 0; j < 8; ++j) {
                        const cv::Point u(cur.x + kDx[j], cur.y + kDy[j]);
                        if (!on(u.x, u.y) || u == prev) {
                            continue;
                        }
                        if (nodeId(u) >= 0 && !(nodeId(u) == n && path.size() <= 2)) {
                            end = nodeId(u);
                            next = u;
                            break;
                        }
                        if (nodeId(u) < 0 && !visited(u)) {
                            next = u;
                        }
                    }
                    if (next.x < 0) {
                        break;
                    }
                    path.push_back(next);
                    if (end >= 0) {
                        break;
                    }
                    visited(next) = 1;
                    prev = cur;
                    cur = next;
                }
                if (end >= 0 && end != n) {
                    Graph::Edge e{n, end, path, 0.0};
                    e.len = chainLength(e.px);
                    g.edges.push_back(std::move(e));
                }
            }
        }
    }
    return g;
}

// Keeps a spanning tree (drops edges that close a cycle; the mask has no holes, so only
// junction clusters make them) and merges nodes joined by very short junction-junction edges.
void makeTree(Graph& g) {
    std::vector<int> comp(g.nodes.size());
    std::iota(comp.begin(), comp.end(), 0);
    const auto find = [&](int x) {
        while (comp[static_cast<std::size_t>(x)] != x) {
            x = comp[static_cast<std::size_t>(x)] =
                comp[static_cast<std::size_t>(comp[static_cast<std::size_t>(x)])];
        }
        return x;
    };
    std::vector<int> order(g.edges.size());
    std::iota(order.begin(), order.end(), 0);
    std::sort(order.begin(), order.end(), [&](int a, int b) {
        return g.edges[static_cast<std::size_t>(a)].len < g.edges[static_cast<std::size_t>(b)].len;
    });
    for (int e : order) {
        auto& ed = g.edges[static_cast<std::size_t>(e)];
        const int ra = find(ed.a), rb = find(ed.b);
        if (ra == rb) {
            ed.alive = false;
        } else {
            comp[static_cast<std::size_t>(ra)] = rb;
        }
    }
}

// Keeps the connected piece of the graph around the thickest node (a tracing dead end can cut a
// chain; what is cut off is dropped rather than left unreachable).
void keepConnected(Graph& g) {
    int core = -1;
    for (int n = 0; n < static_cast<int>(g.nodes.size()); ++n) {
        if (g.nodes[static_cast<std::size_t>(n)].alive &&
            (core < 0 ||
             g.nodes[static_cast<std::size_t>(n)].r > g.nodes[static_cast<std::size_t>(core)].r)) {
            core = n;
        }
    }
    std::vector<std::uint8_t> seen(g.nodes.size(), 0);
    if (core >= 0) {
        std::vector<int> stack{core};
        seen[static_cast<std::size_t>(core)] = 1;
        while (!stack.empty()) {
            const int u = stack.back();
            stack.pop_back();
            for (int e : g.edgesOf(u)) {
                const int v = g.other(e, u);
                if (!seen[static_cast<std::size_t>(v)]) {
                    seen[static_cast<std::size_t>(v)] = 1;
                    stack.push_back(v);
                }
            }
        }
    }
    for (std::size_t n = 0; n < g.nodes.size(); ++n) {
        if (!seen[n]) {
            g.nodes[n].alive = false;
        }
    }
    for (auto& e : g.edges) {
        if (!seen[static_cast<std::size_t>(e.a)] || !seen[static_cast<std::size_t>(e.b)]) {
            e.alive = false;
        }
    }
}

// Joins the two edges of a degree-2 node into one.
void mergeDegreeTwo(Graph& g) {
    for (int n = 0; n < static_cast<int>(g.nodes.size()); ++n) {
        if (!g.nodes[static_cast<std::size_t>(n)].alive) {
            continue;
        }
        const auto es = g.edgesOf(n);
        if (es.size() != 2) {
            continue;
        }
        auto& e1 = g.edges[static_cast<std::size_t>(es[0])];
        auto& e2 = g.edges[static_cast<std::size_t>(es[1])];
        const int a = g.other(es[0], n), b = g.other(es[1], n);
        if (a == b) {
            continue;
        }
        // a -> n along e1, then n -> b along e2.
        std::vector<cv::Point> p1 = e1.px, p2 = e2.px;
        if (e1.a != a) {
            std::reverse(p1.begin(), p1.end());
        }
        if (e2.a != n) {
            std::reverse(p2.begin(), p2.end());
        }
        p1.insert(p1.end(), p2.begin() + 1, p2.end());
        Graph::Edge merged{a, b, std::move(p1), 0.0};
        merged.len = chainLength(merged.px);
        e1.alive = false;
        e2.alive = false;
        g.nodes[static_cast<std::size_t>(n)].alive = false;
        g.edges.push_back(std::move(merged));
    }
}

// Removes the spurs that boundary bumps give the medial axis: a leaf branch that hardly reaches
// past its junction's inscribed circle is no limb.
void prune(Graph& g, double height) {
    for (bool changed = true; changed;) {
        changed = false;
        int bestLeaf = -1, bestEdge = -1;
        double bestLen = kInf;
        for (int n = 0; n < static_cast<int>(g.nodes.size()); ++n) {
            if (!g.nodes[static_cast<std::size_t>(n)].alive) {
                continue;
            }
            const auto es = g.edgesOf(n);
            if (es.size() != 1) {
                continue;
            }
            const int j = g.other(es[0], n);
            if (g.degree(j) < 3) {
                continue;
            }
            const auto& e = g.edges[static_cast<std::size_t>(es[0])];
            const double rl = g.nodes[static_cast<std::size_t>(n)].r;
            const double rj = g.nodes[static_cast<std::size_t>(j)].r;
            const bool spur = e.len < 3.0 || (e.len + rl < 1.3 * rj && e.len < 0.2 * height);
            if (spur && e.len < bestLen) {
                bestLen = e.len;
                bestLeaf = n;
                bestEdge = es[0];
            }
        }
        if (bestLeaf >= 0) {
            g.edges[static_cast<std::size_t>(bestEdge)].alive = false;
            g.nodes[static_cast<std::size_t>(bestLeaf)].alive = false;
            mergeDegreeTwo(g);
            changed = true;
        }
    }
}

// The tree rooted at one node: parents, hop depths and arc-length depths.
struct Rooted {
    std::vector<int> parent, parentEdge, hops;
    std::vector<double> depth;

    int lca(int a, int b) const {
        while (hops[static_cast<std::size_t>(a)] > hops[static_cast<std::size_t>(b)]) {
            a = parent[static_cast<std::size_t>(a)];
        }
        while (hops[static_cast<std::size_t>(b)] > hops[static_cast<std::size_t>(a)]) {
            b = parent[static_cast<std::size_t>(b)];
        }
        while (a != b) {
            a = parent[static_cast<std::size_t>(a)];
            b = parent[static_cast<std::size_t>(b)];
        }
        return a;
    }
};

Rooted root(const Graph& g, int r) {
    Rooted t;
    const std::size_t n = g.nodes.size();
    t.parent.assign(n, -1);
    t.parentEdge.assign(n, -1);
    t.hops.assign(n, -1);
    t.depth.assign(n, kInf);
    std::queue<int> q;
    q.push(r);
    t.hops[static_cast<std::size_t>(r)] = 0;
    t.depth[static_cast<std::size_t>(r)] = 0.0;
    while (!q.empty()) {
        const int u = q.front();
        q.pop();
        for (int e : g.edgesOf(u)) {
            const int v = g.other(e, u);
            if (t.hops[static_cast<std::size_t>(v)] >= 0) {
                continue;
            }
            t.hops[static_cast<std::size_t>(v)] = t.hops[static_cast<std::size_t>(u)] + 1;
            t.depth[static_cast<std::size_t>(v)] =
                t.depth[static_cast<std::size_t>(u)] + g.edges[static_cast<std::size_t>(e)].len;
            t.parent[static_cast<std::size_t>(v)] = u;
            t.parentEdge[static_cast<std::size_t>(v)] = e;
            q.push(v);
        }
    }
    return t;
}

// Pixels from node `from` up to its ancestor `to` (inclusive), in that order.
std::vector<cv::Point2d> upPath(const Graph& g, const Rooted& t, int from, int to) {
    std::vector<cv::Point2d> out;
    int u = from;
    while (u != to && u >= 0) {
        const int e = t.parentEdge[static_cast<std::size_t>(u)];
        const auto& ed = g.edges[static_cast<std::size_t>(e)];
        std::vector<cv::Point> px = ed.px;
        if (ed.a != u) {
            std::reverse(px.begin(), px.end());
        }
        for (std::size_t i = out.empty() ? 0 : 1; i < px.size(); ++i) {
            out.emplace_back(px[i]);
        }
        u = t.parent[static_cast<std::size_t>(u)];
    }
    if (out.empty()) {
        out.push_back(g.nodes[static_cast<std::size_t>(from)].p);
    }
    return out;
}

// Pixels from `a` to `b` through their lowest common ancestor.
std::vector<cv::Point2d> pathBetween(const Graph& g, const Rooted& t, int a, int b) {
    const int c = t.lca(a, b);
    auto pa = upPath(g, t, a, c);
    auto pb = upPath(g, t, b, c);
    std::reverse(pb.begin(), pb.end());
    pa.insert(pa.end(), pb.begin() + (pb.empty() ? 0 : 1), pb.end());
    return pa;
}

// The point at arc-length fraction `f` of a polyline.
cv::Point2d along(const std::vector<cv::Point2d>& path, double f) {
    if (path.size() < 2) {
        return path.empty() ? cv::Point2d() : path[0];
    }
    double total = 0.0;
    for (std::size_t i = 1; i < path.size(); ++i) {
        total += cv::norm(path[i] - path[i - 1]);
    }
    double want = std::clamp(f, 0.0, 1.0) * total, acc = 0.0;
    for (std::size_t i = 1; i < path.size(); ++i) {
        const double d = cv::norm(path[i] - path[i - 1]);
        if (acc + d >= want && d > 0) {
            return path[i - 1] + (path[i] - path[i - 1]) * ((want - acc) / d);
        }
        acc += d;
    }
    return path.back();
}

double radiusAt(const cv::Mat1f& dt, cv::Point2d p) {
    const int x = std::clamp(static_cast<int>(std::lround(p.x)), 0, dt.cols - 1);
    const int y = std::clamp(static_cast<int>(std::lround(p.y)), 0, dt.rows - 1);
    return dt(y, x);
}

// Along `path` (from a limb's end inwards), where the limb enters the body: the first point past
// a third of the way whose inscribed radius clearly exceeds the limb's own (the median over its
// outer part); 80% of the way when it never does.
std::size_t entry(const std::vector<cv::Point2d>& path, const cv::Mat1f& dt, double height) {
    const std::size_t n = path.size();
    if (n < 3) {
        return n == 0 ? 0 : n - 1;
    }
    std::vector<double> r(n);
    for (std::size_t i = 0; i < n; ++i) {
        r[i] = radiusAt(dt, path[i]);
    }
    std::vector<double> outer(r.begin() + static_cast<std::ptrdiff_t>(n / 6),
                              r.begin() + static_cast<std::ptrdiff_t>(std::max(n / 6 + 1, n / 2)));
    std::nth_element(outer.begin(), outer.begin() + static_cast<std::ptrdiff_t>(outer.size() / 2),
                     outer.end());
    const double limb = outer[outer.size() / 2];
    const double threshold = std::max(1.6 * limb, limb + 0.01 * height + 1.0);
    for (std::size_t i = n / 3; i < n; ++i) {
        if (r[i] > threshold) {
            return i;
        }
    }
    return n * 8 / 10;
}

// The middle joint of a limb (elbow, knee) on `path` from its distal end to its proximal one:
// where the limb bends most between 30% and 70% of its length when it clearly bends (more than
// 25 degrees over a fifth of its length on each side), else halfway.
cv::Point2d bend(const std::vector<cv::Point2d>& path) {
    if (path.size() < 5) {
        return along(path, 0.5);
    }
    std::vector<double> s(path.size(), 0.0);
    for (std::size_t i = 1; i < path.size(); ++i) {
        s[i] = s[i - 1] + cv::norm(path[i] - path[i - 1]);
    }
    const double total = s.back();
    const auto at = [&](double d) {
        return along(path, d / std::max(total, 1e-9));
    };
    double bestAngle = 40.0 * CV_PI / 180.0;
    cv::Point2d best = along(path, 0.5);
    for (std::size_t i = 0; i < path.size(); ++i) {
        if (s[i] < 0.35 * total || s[i] > 0.65 * total) {
            continue;
        }
        const cv::Point2d a = path[i] - at(s[i] - 0.2 * total);
        const cv::Point2d b = at(s[i] + 0.2 * total) - path[i];
        const double c = a.dot(b) / std::max(1e-9, cv::norm(a) * cv::norm(b));
        const double angle = std::acos(std::clamp(c, -1.0, 1.0));
        if (angle > bestAngle) {
            bestAngle = angle;
            best = path[i];
        }
    }
    return best;
}

struct Roles {
    int head = -1, arm[2] = {-1, -1}, leg[2] = {-1, -1};
    double score = -kInf;
};

// The figure at the working scale: the area-averaged mask where it covers at least half a work
// pixel, opened (3x3) to take specks and hairline spurs off the outline. A limb drawn as one pen
// line is no spur, though: a 6 px line is a pixel wide here (the opening removes it) and a 2 px
// one less than half (the threshold does). So what the figure covers at all (`anyCover`) and
// the opening left out is put back where it is a line of its own: a piece at least `limbLong`
// long once the figure's rim (the pixels next to the opened figure) is set aside, with the rim
// pixels that join it to the figure; and any other piece that joins two pieces which would
// fall apart without it (a stick figure's hips).
cv::Mat1b figureAtWorkScale(const cv::Mat1b& scaled, bool anyCover, int limbLong) {
    const cv::Mat1b kernel = cv::getStructuringElement(cv::MORPH_ELLIPSE, {3, 3});
    cv::Mat1b out, covered, near;
    cv::threshold(scaled, covered, 127, 255, cv::THRESH_BINARY);
    cv::morphologyEx(covered, out, cv::MORPH_OPEN, kernel);
    if (anyCover) {
        cv::threshold(scaled, covered, 0, 255, cv::THRESH_BINARY);
    }
    const cv::Mat1b lost = image::eval(covered & ~out);
    cv::dilate(out, near, kernel);
    cv::Mat1i pieces;
    cv::Mat stats, centroids;
    const int n =
        cv::connectedComponentsWithStats(lost & ~near, pieces, stats, centroids, 8, CV_32S);
    cv::Mat1b lines(out.size(), std::uint8_t{0});
    for (int y = 0; y < out.rows; ++y) {
        const int* l = pieces.ptr<int>(y);
        std::uint8_t* o = lines.ptr<std::uint8_t>(y);
        for (int x = 0; x < out.cols; ++x) {
            if (l[x] > 0 && std::max(stats.at<int>(l[x], cv::CC_STAT_WIDTH),
                                     stats.at<int>(l[x], cv::CC_STAT_HEIGHT)) >= limbLong) {
                o[x] = 255;
            }
        }
    }
    if (n > 1) {
        cv::Mat1b joined;
        cv::dilate(lines, joined, kernel);
        out |= lines | (joined & lost);
    }
    // Pieces still left out that touch two or more pieces of the figure (8-neighbours) go back.
    cv::Mat1i figure;
    const int m =
        cv::connectedComponentsWithStats(lost & ~out, pieces, stats, centroids, 8, CV_32S);
    if (m <= 1) {
        return out;
    }
    cv::connectedComponents(out, figure, 8, CV_32S);
    std::vector<int> first(static_cast<std::size_t>(m), 0);
    std::vector<std::uint8_t> bridge(static_cast<std::size_t>(m), 0);
    for (int y = 0; y < out.rows; ++y) {
        for (int x = 0; x < out.cols; ++x) {
            const int l = pieces(y, x);
            if (l <= 0 || bridge[static_cast<std::size_t>(l)]) {
                continue;
            }
            int& f = first[static_cast<std::size_t>(l)];
            for (int dy = -1; dy <= 1; ++dy) {
                for (int dx = -1; dx <= 1; ++dx) {
                    const int yy = y + dy, xx = x + dx;
                    if (yy < 0 || xx < 0 || yy >= out.rows || xx >= out.cols) {
                        continue;
                    }
                    const int q = figure(yy, xx);
                    if (q > 0 && f == 0) {
                        f = q;
                    } else if (q > 0 && q != f) {
                        bridge[static_cast<std::size_t>(l)] = 1;
                    }
                }
            }
        }
    }
    for (int y = 0; y < out.rows; ++y) {
        const int* l = pieces.ptr<int>(y);
        std::uint8_t* o = out.ptr<std::uint8_t>(y);
        for (int x = 0; x < out.cols; ++x) {
            if (l[x] > 0 && bridge[static_cast<std::size_t>(l[x])]) {
                o[x] = 255;
            }
        }
    }
    return out;
}

}  // namespace

Result<SkeletonFit> fitSkeleton(const cv::Mat1b& mask, const SkeletonOptions& options) {
    if (mask.empty() || cv::countNonZero(mask) == 0) {
        return fail(Errc::NoFigure, "the figure mask is empty");
    }
    const cv::Rect box = cv::boundingRect(mask);
    // The box's height to workHeight, its width to at most 4 workHeight (a flat mark scaled by
    // its height alone would be tens of thousands of pixels wide).
    const double s =
        std::min(options.workHeight / static_cast<double>(std::max(1, box.height)),
                 4.0 * options.workHeight / static_cast<double>(std::max(1, box.width)));
    const int pad = 3;
    const cv::Size ws(std::max(1, static_cast<int>(std::lround(box.width * s))),
                      std::max(1, static_cast<int>(std::lround(box.height * s))));
    cv::Mat1b work(ws.height + 2 * pad, ws.width + 2 * pad, std::uint8_t{0});
    {
        cv::Mat1b scaled;
        cv::resize(mask(box), scaled, ws, 0, 0, s < 1.0 ? cv::INTER_AREA : cv::INTER_LINEAR);
        scaled.copyTo(work(cv::Rect(pad, pad, ws.width, ws.height)));
    }
    // Work px -> mask px.
    const auto toMask = [&](cv::Point2d p) {
        return glm::dvec2((p.x - pad) / s + box.x, (p.y - pad) / s + box.y);
    };
    {
        // Pen lines thinner than half a work pixel (2 px on a 900 px figure) vanish at the
        // threshold, and the figure with them (its head is left): then every pixel the figure
        // covers at all counts.
        const int limbLong = std::max(4, ws.height / 10);
        cv::Mat1b shape = image::largestComponent(figureAtWorkScale(work, false, limbLong));
        if (s < 1.0 && cv::boundingRect(shape).height < 0.8 * ws.height) {
            shape = image::largestComponent(figureAtWorkScale(work, true, limbLong));
        }
        work = image::fillHoles(shape);
    }
    if (cv::countNonZero(work) == 0) {
        return fail(Errc::NoFigure, "the figure is too thin to find its shape");
    }
    cv::Mat1f dt;
    cv::distanceTransform(work, dt, cv::DIST_L2, cv::DIST_MASK_5);
    const cv::Rect wb = cv::boundingRect(work);
    const double H = wb.height, W = wb.width;
    const double y0 = wb.y;

    Graph g = buildGraph(thin(work), dt);
    makeTree(g);
    keepConnected(g);
    mergeDegreeTwo(g);
    prune(g, H);

    std::vector<int> leaves;
    for (int n = 0; n < static_cast<int>(g.nodes.size()); ++n) {
        if (g.nodes[static_cast<std::size_t>(n)].alive && g.degree(n) == 1) {
            leaves.push_back(n);
        }
    }
    SkeletonFit fit;
    fit.ends = static_cast<int>(leaves.size());
    for (const auto& e : g.edges) {
        if (e.alive) {
            std::vector<cv::Point2d> poly;
            for (const auto& p : e.px) {
                const auto q = toMask(cv::Point2d(p));
                poly.emplace_back(q.x, q.y);
            }
            fit.axis.push_back(std::move(poly));
        }
    }
    // Keep the 12 most prominent ends (branch length + radius) for the role search.
    if (leaves.size() > 12) {
        std::vector<std::pair<double, int>> prom;
        for (int l : leaves) {
            const int e = g.edgesOf(l)[0];
            prom.emplace_back(-(g.edges[static_cast<std::size_t>(e)].len +
                                g.nodes[static_cast<std::size_t>(l)].r),
                              l);
        }
        std::sort(prom.begin(), prom.end());
        leaves.clear();
        for (std::size_t i = 0; i < 12; ++i) {
            leaves.push_back(prom[i].second);
        }
    }

    const auto P = [&](int n) {
        return g.nodes[static_cast<std::size_t>(n)].p;
    };
    const auto yn = [&](int n) {
        return (P(n).y - y0) / H;
    };

    // How far each end reaches out of the body at its branch point (fraction of the height): a
    // limb sticks out, a bump of the outline hardly does.
    std::vector<double> reach;
    for (int l : leaves) {
        const int e = g.edgesOf(l)[0];
        const int jn = g.other(e, l);
        reach.push_back((g.edges[static_cast<std::size_t>(e)].len +
                         g.nodes[static_cast<std::size_t>(l)].r -
                         g.nodes[static_cast<std::size_t>(jn)].r) /
                        H);
    }
    // Where each end's limb enters the body, on its way to the body's thickest place (the core):
    // arms enter above the legs, whatever the medial axis's junctions look like in a blobby body.
    std::vector<double> entryY;
    {
        int core = -1;
        for (int n = 0; n < static_cast<int>(g.nodes.size()); ++n) {
            if (g.nodes[static_cast<std::size_t>(n)].alive &&
                (core < 0 || g.nodes[static_cast<std::size_t>(n)].r >
                                 g.nodes[static_cast<std::size_t>(core)].r)) {
                core = n;
            }
        }
        const Rooted tc = core >= 0 ? root(g, core) : Rooted{};
        for (int l : core >= 0 ? leaves : std::vector<int>{}) {
            const auto path = upPath(g, tc, l, core);
            entryY.push_back((path[entry(path, dt, H)].y - y0) / H);
        }
    }
    Roles best;
    if (leaves.size() >= 5) {
        for (int h : leaves) {
            const Rooted t = root(g, h);
            const auto D = [&](int n) {
                return t.depth[static_cast<std::size_t>(n)] / H;
            };
            for (std::size_t i = 0; i < leaves.size(); ++i) {
                for (std::size_t j = i + 1; j < leaves.size(); ++j) {
                    const int f1 = leaves[i], f2 = leaves[j];
                    if (f1 == h || f2 == h) {
                        continue;
                    }
                    const int pel = t.lca(f1, f2);
                    const double leg1 = D(f1) - D(pel), leg2 = D(f2) - D(pel);
                    double base = 3.0 * (yn(f1) + yn(f2)) / 2.0 + 2.0 * (1.0 - yn(h));
                    base -= 4.0 * std::max(0.0, 0.25 - (yn(pel) - yn(h)));
                    // Legs reach well below the pelvis (a fifth of the height at least): two ends
                    // of one foot are no pair of feet.
                    base -= 4.0 * std::max(0.0, 0.22 - (yn(f1) - yn(pel)));
                    base -= 4.0 * std::max(0.0, 0.22 - (yn(f2) - yn(pel)));
                    base += std::min(0.5, std::min(leg1, leg2));
                    base -= std::abs(leg1 - leg2) / std::max(1e-6, leg1 + leg2);
                    base -= std::abs(P(h).x - P(pel).x) / W;
                    if ((P(f1).x - P(pel).x) * (P(f2).x - P(pel).x) < 0) {
                        base += 0.3;
                    }
                    if (base + 2.5 < best.score) {
                        continue;  // the arms add at most about 2.5
                    }
                    for (std::size_t k = 0; k < leaves.size(); ++k) {
                        for (std::size_t m = k + 1; m < leaves.size(); ++m) {
                            const int a1 = leaves[k], a2 = leaves[m];
                            if (a1 == h || a2 == h || a1 == f1 || a1 == f2 || a2 == f1 ||
                                a2 == f2) {
                                continue;
                            }
                            double sc = base;
                            const double legEntry = std::min(entryY[i], entryY[j]);
                            sc -= 2.0 * std::max(0.0, entryY[k] - legEntry + 0.05);
                            sc -= 2.0 * std::max(0.0, entryY[m] - legEntry + 0.05);
                            const int s1 = t.lca(a1, pel), s2 = t.lca(a2, pel);
                            double arm[2] = {D(a1) - D(s1), D(a2) - D(s2)};
                            const int sh[2] = {s1, s2}, hand[2] = {a1, a2};
                            for (int q = 0; q < 2; ++q) {
                                if (sh[q] == pel) {
                                    sc -= 0.2;
                                }
                                sc -= 2.0 *
                                      std::max(0.0, yn(hand[q]) - std::min(yn(f1), yn(f2)) + 0.05);
                                sc -= 3.0 * std::max(0.0, yn(h) - yn(sh[q]));
                            }
                            sc += std::min(0.5, std::min(arm[0], arm[1]));
                            sc += 1.5 * std::min(0.4, std::min(reach[static_cast<std::size_t>(k)],
                                                               reach[static_cast<std::size_t>(m)]));
                            sc -= 0.5 * std::abs(arm[0] - arm[1]) / std::max(1e-6, arm[0] + arm[1]);
                            if ((P(a1).x - P(s1).x) * (P(a2).x - P(s2).x) < 0) {
                                sc += 0.5;
                            }
                            if (sc > best.score) {
                                best = {h, {a1, a2}, {f1, f2}, sc};
                            }
                        }
                    }
                }
            }
        }
    }

    std::array<cv::Point2d, kJointCount> j{};
    const auto set = [&](Joint which, cv::Point2d p) {
        j[static_cast<std::size_t>(index(which))] = p;
    };
    if (best.head >= 0) {
        const Rooted t = root(g, best.head);
        const int pel = t.lca(best.leg[0], best.leg[1]);
        const int s1 = t.lca(best.arm[0], pel), s2 = t.lca(best.arm[1], pel);
        const int top =
            t.hops[static_cast<std::size_t>(s1)] <= t.hops[static_cast<std::size_t>(s2)] ? s1 : s2;

        // The head point (the predecessor's "neck" is the nose): the centre of the head, the
        // widest place above the narrowest one (the neck) on the way from the head's end down
        // to the shoulders; without a neck, 60% of that way.
        const auto headPath = upPath(g, t, top, best.head);  // from the shoulders up
        std::vector<double> r;
        for (const auto& p : headPath) {
            r.push_back(radiusAt(dt, p));
        }
        cv::Point2d headPoint = along(headPath, 0.4);
        if (headPath.size() >= 3) {
            const std::size_t n = headPath.size();
            std::size_t neck = 0;
            for (std::size_t i = 0; i < n * 8 / 10; ++i) {
                if (r[i] < r[neck]) {
                    neck = i;
                }
            }
            std::size_t widest = neck;
            for (std::size_t i = neck; i < n; ++i) {
                if (r[i] > r[widest]) {
                    widest = i;
                }
            }
            if (r[neck] < 0.8 * r[widest]) {
                headPoint = headPath[widest];
            }
        }
        set(Joint::Neck, headPoint);

        cv::Point2d shoulder[2], hand[2], elbow[2];
        for (int q = 0; q < 2; ++q) {
            const int sj = q == 0 ? s1 : s2;
            auto path = pathBetween(g, t, best.arm[q], sj);  // from the hand in
            const std::size_t in = entry(path, dt, H);
            shoulder[q] = path[in];
            hand[q] = P(best.arm[q]);
            elbow[q] = bend(std::vector<cv::Point2d>(
                path.begin(), path.begin() + static_cast<std::ptrdiff_t>(in) + 1));
        }
        cv::Point2d hipP[2], knee[2], foot[2];
        std::vector<cv::Point2d> legPath[2];
        for (int q = 0; q < 2; ++q) {
            auto path = pathBetween(g, t, best.leg[q], pel);  // from the foot in
            legPath[q] = path;
            const std::size_t in = entry(path, dt, H);
            hipP[q] = path[in];
            // The ankle: the leg's end pulled back by the foot's radius.
            const double rf = g.nodes[static_cast<std::size_t>(best.leg[q])].r;
            std::size_t ankle = 0;
            while (ankle + 1 < in && cv::norm(path[ankle] - path[0]) < rf) {
                ++ankle;
            }
            // A foot drawn sideways makes an L with the shin: the leg's end is then the toe, and
            // the ankle is the corner: the point of the leg's lower 45% farthest from the chord of
            // its lower 55%.
            {
                double arc = 0.0, total = 0.0;
                for (std::size_t i = 1; i <= in; ++i) {
                    total += cv::norm(path[i] - path[i - 1]);
                }
                std::size_t end = 0;
                while (end + 1 <= in && arc < 0.55 * total) {
                    arc += cv::norm(path[end + 1] - path[end]);
                    ++end;
                }
                const cv::Point2d a = path[0], b = path[end];
                const double chord = cv::norm(b - a);
                double far = 0.0, along = 0.0;
                std::size_t corner = 0;
                for (std::size_t i = 0; i <= end; ++i) {
                    along += i > 0 ? cv::norm(path[i] - path[i - 1]) : 0.0;
                    if (along > 0.45 * total) {
                        break;  // the knee's side of the leg
                    }
                    const cv::Point2d v = path[i] - a;
                    const double d =
                        chord > 0 ? std::abs(v.x * (b - a).y - v.y * (b - a).x) / chord : 0.0;
                    if (d > far) {
                        far = d;
                        corner = i;
                    }
                }
                if (chord > 0 && far > 0.18 * chord && corner > ankle) {
                    ankle = corner;
                }
            }
            foot[q] = path[ankle];
            knee[q] =
                bend(std::vector<cv::Point2d>(path.begin() + static_cast<std::ptrdiff_t>(ankle),
                                              path.begin() + static_cast<std::ptrdiff_t>(in) + 1));
        }
        // The hips: where the legs enter the body when that is about where a standing figure
        // has them (48% of the way from the shoulders down to the ankles: the mean of the
        // predecessor's annotated characters); a dress or a coat hides that place, and a blobby
        // body bends the medial axis away from the leg early, so otherwise at that proportional
        // height, on the line of the leg below it.
        {
            const double shoulderY = (shoulder[0].y + shoulder[1].y) / 2.0;
            const double footY = (foot[0].y + foot[1].y) / 2.0;
            const double hipY = shoulderY + 0.48 * (footY - shoulderY);
            for (int q = 0; q < 2; ++q) {
                if (std::abs(hipP[q].y - hipY) < 0.08 * H) {
                    continue;
                }
                std::vector<cv::Point2f> leg;
                for (const auto& p : legPath[q]) {
                    if (p.y > hipY) {
                        leg.emplace_back(static_cast<float>(p.x), static_cast<float>(p.y));
                    }
                }
                double x = hipP[q].x;
                if (leg.size() >= 4) {
                    cv::Vec4f line;
                    cv::fitLine(leg, line, cv::DIST_HUBER, 0, 0.01, 0.01);
                    if (std::abs(line[1]) > 0.3) {  // not a horizontal leg
                        x = line[2] + (hipY - line[3]) * line[0] / line[1];
                    }
                }
                hipP[q] = {x, hipY};
                // The knee between the ankle and the path's point nearest the new hip.
                const auto& path = legPath[q];
                std::size_t ankle = 0, near = 0;
                for (std::size_t i = 0; i < path.size(); ++i) {
                    if (path[i] == foot[q]) {
                        ankle = i;
                    }
                    if (cv::norm(path[i] - hipP[q]) < cv::norm(path[near] - hipP[q])) {
                        near = i;
                    }
                }
                if (near > ankle + 1) {
                    knee[q] = bend(std::vector<cv::Point2d>(
                        path.begin() + static_cast<std::ptrdiff_t>(ankle),
                        path.begin() + static_cast<std::ptrdiff_t>(near) + 1));
                }
            }
        }
        // The figure's right is on the drawing's left (front-facing).
        const int ra = hand[0].x + shoulder[0].x <= hand[1].x + shoulder[1].x ? 0 : 1;
        const int rl = foot[0].x + hipP[0].x <= foot[1].x + hipP[1].x ? 0 : 1;
        set(Joint::RightShoulder, shoulder[ra]);
        set(Joint::RightElbow, elbow[ra]);
        set(Joint::RightHand, hand[ra]);
        set(Joint::LeftShoulder, shoulder[1 - ra]);
        set(Joint::LeftElbow, elbow[1 - ra]);
        set(Joint::LeftHand, hand[1 - ra]);
        set(Joint::RightHip, hipP[rl]);
        set(Joint::RightKnee, knee[rl]);
        set(Joint::RightFoot, foot[rl]);
        set(Joint::LeftHip, hipP[1 - rl]);
        set(Joint::LeftKnee, knee[1 - rl]);
        set(Joint::LeftFoot, foot[1 - rl]);
        const cv::Point2d rootP = (hipP[0] + hipP[1]) / 2.0;
        set(Joint::Root, rootP);
        set(Joint::Hip, rootP);
        set(Joint::Torso, (shoulder[0] + shoulder[1]) / 2.0);
        fit.confidence = std::clamp((best.score - 4.0) / 5.0, 0.0, 1.0);
        // Long ends left over are limbs a biped does not have (a third arm, a tail, the other
        // pair of an animal's legs).
        for (std::size_t i = 0; i < leaves.size(); ++i) {
            const int l = leaves[i];
            const bool used = l == best.head || l == best.arm[0] || l == best.arm[1] ||
                              l == best.leg[0] || l == best.leg[1];
            if (!used && reach[i] >= 0.2) {
                ++fit.extraLimbs;
            }
        }
        if (fit.extraLimbs > 0) {
            fit.confidence *= fit.extraLimbs >= 2 ? 0.4 : 0.7;
        }
        fit.note =
            std::to_string(fit.ends) + " ends on the medial axis; head, hands and feet assigned" +
            (fit.extraLimbs ? "; " + std::to_string(fit.extraLimbs) + " more limb(s) than a biped"
                            : "");
    } else {
        // Too few ends (a blob, arms against the body): a standing figure's proportions in the
        // mask's box.
        fit.fallback = true;
        const auto at = [&](double fx, double fy) {
            return cv::Point2d(wb.x + fx * W, y0 + fy * H);
        };
        set(Joint::Neck, at(0.5, 0.12));
        set(Joint::Torso, at(0.5, 0.3));
        set(Joint::RightShoulder, at(0.35, 0.3));
        set(Joint::LeftShoulder, at(0.65, 0.3));
        set(Joint::RightElbow, at(0.2, 0.42));
        set(Joint::LeftElbow, at(0.8, 0.42));
        set(Joint::RightHand, at(0.08, 0.52));
        set(Joint::LeftHand, at(0.92, 0.52));
        set(Joint::Root, at(0.5, 0.58));
        set(Joint::Hip, at(0.5, 0.58));
        set(Joint::RightHip, at(0.38, 0.6));
        set(Joint::LeftHip, at(0.62, 0.6));
        set(Joint::RightKnee, at(0.36, 0.78));
        set(Joint::LeftKnee, at(0.64, 0.78));
        set(Joint::RightFoot, at(0.35, 0.95));
        set(Joint::LeftFoot, at(0.65, 0.95));
        fit.confidence = 0.1;
        fit.note = "only " + std::to_string(fit.ends) +
                   " ends on the medial axis: joints placed by a standing figure's proportions";
    }
    // Every joint onto the figure: the nearest figure pixel when it fell outside.
    std::vector<cv::Point> inside;
    for (auto& p : j) {
        const int x = std::clamp(static_cast<int>(std::lround(p.x)), 0, work.cols - 1);
        const int y = std::clamp(static_cast<int>(std::lround(p.y)), 0, work.rows - 1);
        if (!work(y, x)) {
            if (inside.empty()) {
                cv::findNonZero(work, inside);
            }
            const auto q =
                *std::min_element(inside.begin(), inside.end(), [&](cv::Point a, cv::Point b) {
                    return std::hypot(a.x - p.x, a.y - p.y) < std::hypot(b.x - p.x, b.y - p.y);
                });
            p = cv::Point2d(q);
        }
    }
    // And onto the mask itself: the working figure can be up to a work pixel fatter (the pen
    // lines put back with the rim pixels that join them, or any coverage counting), so a joint
    // on its rim can lie a few mask pixels outside the drawing. The search is local; a joint
    // with no figure pixel near (none is expected) stays where it is.
    const int snapReach = static_cast<int>(std::ceil(2.0 / s)) + 2;
    const cv::Rect all(0, 0, mask.cols, mask.rows);
    std::vector<cv::Point> near;
    for (std::size_t i = 0; i < j.size(); ++i) {
        glm::dvec2 m = toMask(j[i]);
        const cv::Point c(static_cast<int>(std::lround(m.x)), static_cast<int>(std::lround(m.y)));
        if (!all.contains(c) || !mask(c)) {
            const cv::Rect win =
                cv::Rect(c.x - snapReach, c.y - snapReach, 2 * snapReach + 1, 2 * snapReach + 1) &
                all;
            near.clear();
            if (!win.empty()) {
                cv::findNonZero(mask(win), near);
            }
            const glm::dvec2 from = m;
            double nearest = std::numeric_limits<double>::max();
            for (const cv::Point& q : near) {
                const double d = std::hypot(q.x + win.x - from.x, q.y + win.y - from.y);
                if (d < nearest) {
                    nearest = d;
                    m = glm::dvec2(q.x + win.x, q.y + win.y);
                }
            }
        }
        fit.joints[i] = m;
    }
    return fit;
}

}  // namespace puppet::annotation
